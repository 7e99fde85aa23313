# vsgrasp-perception settings (perception/perception_settings.h)
# the ring detector (ring_detector.h)
ring:
  # Gaussian model of the ring's chromaticity (r, g) = (R, G) / (R + G + B)
  colour:
    mean: [0.076, 0.227]
    covariance:
      - [0.004900000000000001, 0.0]
      - [0.0, 0.004900000000000001]
  # colour threshold: a pixel within this Mahalanobis distance is ring colour [sigma]
  max_mahalanobis: 3.0
  # R+G+B below this is never ring (chromaticity is noise in the dark) [grey levels]
  min_intensity_sum: 60
  # test a quarter of the pixels first, then full resolution around what it found
  coarse_to_fine_segmentation: true
  # smaller blue blobs are ignored [px]
  min_component_area_px: 40
  # smaller rings are ignored [px]
  min_outer_semi_minor_px: 6.0
  # largest components examined per frame
  max_candidates: 64
  # component area / its bounding box area, lower bound
  min_bounding_box_fill: 0.08
  # ... upper bound
  max_bounding_box_fill: 0.55
  # rings reported per frame at most
  max_marks: 16
  # inner / outer diameter of the printed ring (the mark's geometry)
  expected_radius_ratio: 0.8
  # measured ratio's tolerance
  max_radius_ratio_error: 0.06
  # centre offset of the two ellipses, relative to the inner semi-minor axis
  max_concentricity: 0.2
  # m00 / area between the ellipses, lower bound (occlusion lowers it)
  min_fill_ratio: 0.55
  # ... upper bound
  max_fill_ratio: 1.25
  # ellipse fit residual (plus 2 % of the semi-minor axis) [px]
  max_fit_rms_px: 1.5
  # angular sectors the outer boundary must cover [of 16]
  min_outer_coverage_bins: 9
  # ... the inner boundary [of 16]
  min_inner_coverage_bins: 9
  # bright part of the hole vs the ring
  min_hole_brightness_ratio: 1.5
  # fraction of the hole that may be ring colour
  max_hole_blue_fraction: 0.25
  # from the boundary pixels' centres to the edge [px]
  boundary_offset_px: 0.5
# the code reader (code_reader.h)
code:
  # decode QR codes
  read_qr: true
  # decode tag36h11 tags when no QR is decoded
  read_apriltag: true
  # QR fixed patterns matched at least this well: not a tag
  qr_agreement_not_tag: 0.9
  # fraction of a tag's border modules that must be dark
  min_tag_border_agreement: 0.8
  # decoders tried in order until one reads the code
  qr_decoders: ["grid", "zbar"]
  # side of the rectified patch covering the inner disc [px]
  patch_side_px: 136
  # a module more coloured than this is taken as covered (an erasure) [of the contrast]
  grid_max_chroma: 0.3
  # mask pixels neither ink nor paper colour
  mask_occluders: true
  # try the payload's stream hypotheses on a grid that does not decode
  payload_aware_decoding: true
  # check symbols left unused when the payload grammar checks the text
  min_spare_with_payload_check: 1
  # retry a failed grid with the finder patterns matched a module off
  finder_shift_hypothesis: true
  # ... when that fits better by this fraction of a pattern's correlation
  finder_shift_min_gain: 0.1
  # retry a failed grid equalised for the blur
  equalise_blur: true
  # below this the disc holds no code worth decoding [grey levels]
  min_patch_contrast: 25.0
  # agreement with the code's fixed patterns that orients it
  min_orientation_agreement: 0.82
  # Gauss-Newton refinement of the mark's homography
  refine: true
  # refinement iterations [per stage]
  refine_iterations: 6
  # edge samples of the fine stage
  refine_max_samples: 1000
  # edge samples of the coarse stage
  refine_coarse_max_samples: 500
  # a refinement moving a code corner farther is rejected [modules]
  max_refine_shift_modules: 1.5
  # module-centre points every this many rows and columns (0: none) [modules]
  module_grid_stride: 4
  # also publish corners inside the disc for RANSAC matching (the reference's way)
  unordered_corners: false
  # ... at most this many
  max_unordered_corners: 40
  # ... cv::goodFeaturesToTrack's quality level
  unordered_quality: 0.02
# read codes (false: rings only)
read_codes: true
# reuse a tracked ring's decoded code
cache_codes: true
# a ring moved more than this between frames is decoded again [of the outer semi-major axis]
cache_max_shift: 0.3
# ... or whose size changed more than this [relative]
cache_max_size_change: 0.25
# a code that failed is retried with every decoder only this often [frames]
failed_retry_frames: 8
# below this fill ratio a ring is flagged occluded
occluded_fill_ratio: 0.93
