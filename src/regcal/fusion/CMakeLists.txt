# Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
regcal_layer(fusion PCL)

regcal_test_labels(fusion LABELS accuracy slow TESTS
  FuseCloudSynth.PinholeVisiblePartsTakeTheirColourOccludedPartsNone
  FuseCloudSynth.DistortedPinholeVisiblePartsTakeTheirColourOccludedPartsNone
  FuseCloudSynth.FisheyeVisiblePartsTakeTheirColourOccludedPartsNone
  FuseCloudSynth.CoarseLidarKeepsOccludedPointsDark)
regcal_test_labels(fusion LABELS browser cli TESTS
  ReportInBrowser.EveryImageLoadsAndTheTablesAreFilled)
