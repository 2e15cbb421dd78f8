#pragma once
// Comparison measures shared by the studies (studies/) and the comparison of
// measured and simulated beds: image error, correlation, and distances between
// binned probability density functions (PDFs), e.g. porosity PDFs (thesis
// section 6.3.1, Fig. 6.9/6.10).
//
// Conventions
//  * Images are vectors of pixel values in the same pixel order (for ECT the masked
//    pixels in ascending flat order); values are finite.
//  * A binned PDF is given by its probability MASS per bin, p_k >= 0, on bins of equal
//    width w shared by both PDFs (same first bin, same count). A density d_k (per unit
//    of the variable) has mass p_k = d_k * w. "Normalised" means sum_k p_k = 1 (checked
//    to 1e-9 where a distance requires it).
//  * Input errors throw ect::DataError (sizes, non-finite or negative values) or
//    ect::OptionError (bin width), naming the function, the value and the constraint.
#include <Eigen/Core>

namespace ect::metrics {

// Relative image error of an image K against the truth T (n pixels):
//   e = ||K - T||_2 / ||T - mean(T)||_2
// 0 = exact; 1 = as bad as the flat image mean(T). Normalising by the truth's
// deviation from its mean rather than by ||T|| makes e independent of an offset of T
// (a bed that is mostly packed would otherwise give small errors to any image).
// Throws DataError if the sizes differ, n = 0, a value is non-finite, or T is
// constant (e undefined).
double relative_image_error(const Eigen::VectorXd& image, const Eigen::VectorXd& truth);

// Pearson correlation coefficient of two images a, b (n pixels):
//   r = sum_i (a_i - mean a)(b_i - mean b) / sqrt(sum_i (a_i - mean a)^2 sum_i (b_i - mean b)^2)
// in [-1, 1]; 1 for b = s a + c with s > 0. NaN if a or b is constant (r undefined:
// a reconstruction may legitimately be flat). Throws DataError if the sizes differ,
// n = 0 or a value is non-finite.
double correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

// --- Distances between binned PDFs (masses p, q on the same bins) -------------------

// L1 distance  D_1 = sum_k |p_k - q_k|.
// For normalised PDFs D_1 in [0, 2]: 0 = identical, 2 = disjoint supports (it is twice
// the total-variation distance). Unit mass is NOT required, so that PDFs whose range
// does not cover every value (sum p < 1) compare as they are; D_1 is homogeneous, so
// densities on equal bins give D_1(densities) * w = D_1(masses).
// Throws DataError if the sizes differ or a value is negative or non-finite.
double pdf_l1(const Eigen::VectorXd& p, const Eigen::VectorXd& q);

// Hellinger distance  H = sqrt( 1/2 sum_k (sqrt p_k - sqrt q_k)^2 )  in [0, 1]
// (0 = identical, 1 = disjoint supports); H^2 = 1 - sum_k sqrt(p_k q_k) (Bhattacharyya
// coefficient), computed from the sum of squares so that it stays >= 0 in rounding.
// Less dominated than D_1 by a few bins with large mass differences.
// Throws DataError as pdf_l1, and unless both PDFs are normalised.
double pdf_hellinger(const Eigen::VectorXd& p, const Eigen::VectorXd& q);

// Wasserstein-1 (earth mover's) distance of the two PDFs with all mass of bin k at its
// centre x_k = x_0 + k w:
//   W_1 = w sum_k |P_k - Q_k|,   P_k = sum_{j <= k} p_j,  Q_k = sum_{j <= k} q_j
// (the 1D form W_1 = integral |F_P - F_Q| dx of the cumulative distributions). Units of
// the binned variable; a delta shifted by s bins gives W_1 = s w. Unlike D_1 and H it
// grows with how far mass moves, so two narrow PDFs a bin apart are close.
// Throws OptionError unless w is finite and > 0; DataError as pdf_hellinger.
double pdf_wasserstein1(const Eigen::VectorXd& p, const Eigen::VectorXd& q, double bin_width);

// Histograms of two samples a, b as normalised masses on shared bins of width w with
// edges at whole multiples of w: bin i = [i w, (i+1) w), i = first_bin + k, from the
// lowest to the highest bin either sample occupies. Non-finite values are ignored;
// p_k = (finite values of a in bin k) / (finite values of a), likewise q.
struct SamplePdfs {
  double bin_width = 0.0;
  long long first_bin = 0;  // index i of bin k = 0 (lower edge first_bin * bin_width)
  Eigen::VectorXd p, q;     // masses per bin, each summing to 1
};
// Throws OptionError unless w is finite and > 0; DataError if a sample has no finite
// value, or the samples span more than 10^7 bins.
SamplePdfs sample_pdfs(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double bin_width);

}  // namespace ect::metrics
