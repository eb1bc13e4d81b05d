# Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
regcal_layer(region PCL)

regcal_test_labels(region LABELS unit slow TESTS PlanarMeshLocator.ManyTrianglesAgreeWithBruteForce)
