#pragma once
// Motion priors: how a pose moves from one frame to the next. The optimisers centre their search
// on a prior's prediction; Condensation samples its particles from it.
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/track/rng.hpp"
#include "hypotrack/track/search_space.hpp"

namespace hypotrack {

class MotionPrior {
public:
  virtual ~MotionPrior() = default;
  virtual std::string name() const = 0;
  // The most likely pose of the next frame for each of n rows (n × dims back to back), given each
  // row's pose now and one frame before (equal rows: no velocity). Clamped to the limits.
  virtual void predict(const SearchSpace& space, std::span<const double> current, std::span<const double> previous,
                       std::span<double> out) const = 0;
  // A random draw of the next pose per row: the prediction plus the prior's noise, where `noise`
  // scales the noise (1 = as learned or configured). Draws from `rng` row by row, DOF by DOF.
  virtual void sample(const SearchSpace& space, std::span<const double> current, std::span<const double> previous,
                      double noise, Rng& rng, std::span<double> out) const = 0;
};

// x' = x + damping · (x − x_prev), plus Gaussian noise of `noise_steps` steps per DOF.
struct ConstantVelocityOptions {
  double damping = 1.0;      // 0 = a static prior, 1 = full constant velocity
  double noise_steps = 0.5;  // noise standard deviation in SearchSpace steps
  void validate() const;
};
std::unique_ptr<MotionPrior> make_constant_velocity_prior(const ConstantVelocityOptions& options = {});

// A PCA prior learned from walking motion capture (Sidenbladh §5.2, Crombag ch. 4): the poses of
// the DOFs below the root (the limbs) lie near a low-dimensional subspace; the prior predicts
// with constant velocity inside that subspace, damped, and adds noise per component as large as
// the frame-to-frame change of each component in the training motion, plus a small residual
// orthogonal to it. The root's DOFs move by constant velocity with `root_noise_steps`.
struct PcaPriorModel {
  std::vector<std::string> dofs;            // names of the modelled DOFs (PoseSpace DOF names)
  std::string family;                       // skeleton family the names belong to
  double frame_rate = 30.0;                 // Hz the motion was learned at
  std::vector<double> mean;                 // per modelled DOF
  std::vector<std::vector<double>> components;   // k unit vectors over the modelled DOFs
  std::vector<double> variance;             // per component (eigenvalue), degrees²
  std::vector<double> step_sigma;           // per component: std of its frame-to-frame change
  double residual_sigma = 0.0;              // std (degrees) of what the components leave out, per DOF
  double damping = 0.9;                     // velocity damping inside the subspace
  double root_noise_steps = 0.5;
  int training_frames = 0;
  std::vector<std::string> sources;         // files learned from

  void validate() const;                    // Error names the field
  int k() const { return static_cast<int>(components.size()); }
  // Coefficients of a pose of the modelled DOFs (size dofs) and back.
  std::vector<double> project(std::span<const double> x) const;
  std::vector<double> reconstruct(std::span<const double> coefficients) const;
};

struct PcaLearnOptions {
  double rate = 30.0;                // resample every file to about this frame rate (Hz)
  double variance_kept = 0.95;       // smallest share of the variance the components keep
  int max_components = 0;            // 0 = no cap
  int begin = 0, end = -1;           // frames [begin, end) of each file (end -1: to its last frame)
  void validate() const;
};
// Learns from sequences of poses of the modelled DOFs (each frames × dofs.size(), back to back,
// consecutive frames 1 / frame_rate apart). Throws Error for too few frames.
PcaPriorModel learn_pca_prior(const std::vector<std::vector<double>>& sequences, const std::vector<std::string>& dofs,
                              double frame_rate, const PcaLearnOptions& options);
// The BVH files' motion read into Roberts' 22-DOF space of their body and learned; all files must
// be of the same skeleton family. Errors name the file.
PcaPriorModel learn_pca_prior_from_bvh(const std::vector<std::filesystem::path>& files, const PcaLearnOptions& options);

// YAML (docs/tracking.md); the reader's errors name the file and the key.
void write_pca_prior(const std::filesystem::path& path, const PcaPriorModel& model);
PcaPriorModel read_pca_prior(const std::filesystem::path& path);

// The prior over a search space whose DOF names include the model's; throws Error naming a
// missing DOF.
std::unique_ptr<MotionPrior> make_pca_prior(PcaPriorModel model, const SearchSpace& space);

}  // namespace hypotrack
