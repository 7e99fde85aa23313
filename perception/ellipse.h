#pragma once

// Ellipses and conics in the image, and the image of the centre of two
// concentric circles (the mark's ring, docs/method.md §1).
//
// Under perspective the centre of a circle does not project to the centre of its
// image ellipse, nor to the centroid of the ring's pixels. It can be recovered
// exactly from the images of two concentric circles, see
// ConcentricCirclesCentre. Pure functions, no allocation.

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace vsgrasp {

/// An ellipse in pixel coordinates (pixel centres at integers).
struct Ellipse {
  cv::Point2d center;
  double semi_major = 0;
  double semi_minor = 0;
  double angle_rad = 0;  // direction of the major axis from +u toward +v, in (-pi/2, pi/2]

  double Area() const;
};

/// From OpenCV's RotatedRect (full axes, degrees).
Ellipse EllipseFromRotatedRect(const cv::RotatedRect& r);
cv::RotatedRect RotatedRectFromEllipse(const Ellipse& e);

/// The 3x3 symmetric conic C with [u v 1] C [u v 1]^T = 0 on the ellipse, scaled
/// so that x^T C x = (distance in units of the semi-axes)^2 - 1: negative inside.
Eigen::Matrix3d ConicFromEllipse(const Ellipse& e);

/// The ellipse of a conic. Returns false if C is not a real ellipse (a
/// hyperbola, parabola, degenerate or imaginary conic).
bool EllipseFromConic(const Eigen::Matrix3d& C, Ellipse* e);

/// Image of a circle of `radius` (same unit as the homography's input) centred at
/// the plane origin, through the homography image_H_plane: C' = H^-T C H^-1.
Eigen::Matrix3d ImageOfCircle(const Eigen::Matrix3d& image_H_plane, double radius);

/// Result of ConcentricCirclesCentre.
struct ConcentricFit {
  bool ok = false;
  cv::Point2d center_px;     // image of the common centre
  double radius_ratio = 0;   // estimated r_inner / r_outer (projective invariant)
  double concentricity = 0;  // relative split of the double eigenvalue: 0 for exact
                             // images of concentric circles, grows with misfit
};

/// The image of the common centre of two concentric circles from their image
/// conics, and the invariant radius ratio.
///
/// Derivation (pole-polar / pencil of conics). On the mark plane, with the
/// centre at the origin, the circles are C_o = diag(1, 1, -R^2) and
/// C_i = diag(1, 1, -r^2). Then C_i^-1 C_o = diag(1, 1, R^2 / r^2): a double
/// eigenvalue 1 (eigenvectors spanning the line at infinity's points) and a
/// single eigenvalue R^2 / r^2 whose eigenvector is the centre (0, 0, 1). The
/// centre is the point whose polar with respect to both circles is the same line
/// (the line at infinity), which is what C_o c ~ C_i c says. A homography H maps
/// conics as C' = s H^-T C H^-1 (s an arbitrary scale), so
/// C_i'^-1 C_o' = (s_o / s_i) H (C_i^-1 C_o) H^-1: a similar matrix, with the same
/// eigenvalues up to the common factor and eigenvectors mapped by H. Hence the
/// image of the centre is the eigenvector of C_i'^-1 C_o' for the eigenvalue that
/// differs from the other two, and (double / single) = r^2 / R^2 in every view.
/// Both facts are exact for any perspective view; the ratio check of the
/// detector uses this invariant instead of the ratio of the ellipses' axes
/// (which is only approximately 0.8 under perspective).
///
/// Computed in a frame centred on the outer ellipse and scaled by its major
/// semi-axis so the 3x3 eigenproblem is well conditioned.
ConcentricFit ConcentricCirclesCentre(const Ellipse& outer, const Ellipse& inner);

}  // namespace vsgrasp
