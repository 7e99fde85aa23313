# The reference's configuration (docs/method.md §4, §5), read over the built-in
# defaults: vsgrasp-controller --config paper. Only what differs is here; the
# search, the safety limits and the rest are the defaults, so that the two
# configurations compare the servo, not the search. The gains (alpha 0.5,
# lambda1 0.01, lambda 0.15) and Z* = 25 cm are the reference's already.

# Z* = gains.desired_depth_cm (25 cm), the reference's guess, instead of the
# depth at the desired grasp.
depth_from_desired_grasp: false

look_and_move:
  # Corners inside the ring matched between the views by RANSAC, as the
  # reference does, instead of the mark's identified points.
  use_ransac: true

look:
  # LOOK's plane of the mark from its two views and the known arm movement
  # between them (docs/method.md §4.2 step 1), not from one metric view.
  look_plane_from_view: false
