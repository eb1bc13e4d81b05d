# Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
regcal_layer(pipeline)

regcal_test_labels(pipeline LABELS accuracy TESTS
  RecordingCalibration.GenericMasksAndAWholeSweepGiveThePose
  RecordingCalibration.JointFramesOfOneRigBeatEachFrameAlone)
