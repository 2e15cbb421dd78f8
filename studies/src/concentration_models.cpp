// Concentration models on noise-free reconstructions: K_EN -> X -> porosity with every
// model, on FD data of every mixing rule (study_internal.hpp).
#include <cmath>

#include "ect/concentration/concentration.hpp"
#include "study_internal.hpp"

namespace ect::studies::internal {
namespace rc = reconstruct;

void concentration_study(const StudyOptions& options, CaseData& cd, StudyResult& result) {
  CaseInfo& info = cd.info;
  const auto labels = phantom_labels(options.phantoms);
  const int np = static_cast<int>(options.phantoms.size());
  // concentration_method is any of its settings, textbook or product form; the fallback
  // may pick a product form too.
  const auto method = options.concentration_method;
  const long b = result.best_point(info.name, 0.0, &method);
  const long b_any = b >= 0 ? b : result.best_point(info.name, options.noise_levels.front());
  if (b_any >= 0) {
    const MethodSetting st = result.points[static_cast<std::size_t>(b_any)].setting;
    const rc::Reconstructor rec(cd.s_for(st), st.options());
    struct Item {
      int phantom;
      std::string rule;
    };
    std::vector<Item> items;
    std::vector<Eigen::VectorXd> cols;
    // Sharp phantoms: the clean FD data already computed.
    for (int j = 0; j < np; ++j)
      if (options.phantoms[static_cast<std::size_t>(j)].two_phase()) {
        items.push_back({j, "sharp"});
        cols.push_back(cd.c_clean.col(j));
      }
    for (const auto& [rule, rule_name] : concentration::kConcentrationModelNames) {
      std::vector<sim::Phantom> partial;
      std::vector<int> which;
      for (int j = 0; j < np; ++j)
        if (!options.phantoms[static_cast<std::size_t>(j)].two_phase()) {
          partial.push_back(options.phantoms[static_cast<std::size_t>(j)]);
          which.push_back(j);
        }
      if (partial.empty()) break;
      const Eigen::MatrixXd c = sim::fd_capacitances_batch(*cd.data_solver, partial, info.eps_low, info.eps_high, rule);
      info.data_solves += static_cast<long>(partial.size());
      for (std::size_t q = 0; q < partial.size(); ++q) {
        items.push_back({which[q], std::string(rule_name)});
        cols.push_back(c.col(static_cast<Eigen::Index>(q)));
      }
    }
    Eigen::MatrixXd c(cd.c_clean.rows(), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t q = 0; q < cols.size(); ++q) c.col(static_cast<Eigen::Index>(q)) = cols[q];
    const Eigen::MatrixXd cn = sim::normalised_capacitance(c, cd.reference.c_low, cd.reference.c_high);
    Eigen::MatrixXd k;
    rec.reconstruct(cn, k);
    const double km1 = (info.eps_high - info.eps_low) / info.eps_low;
    for (const auto& [model, model_name] : concentration::kConcentrationModelNames) {
      concentration::ConcentrationOptions co;
      co.model = model;
      co.packing_fraction = info.packing_fraction;
      co.k_high = info.eps_high;
      co.k_low = info.eps_low;
      co.range_policy = concentration::RangePolicy::kExtrapolate;
      // Keep the pole -1/g of the inverse outside the extrapolation range (g L <= 1/2).
      const double g = concentration::moebius_parameter(model, km1);
      co.extrapolation_limit = g > 1.0 ? 0.5 / g : 0.5;
      const concentration::ConcentrationConverter conv(co);
      for (std::size_t q = 0; q < items.size(); ++q) {
        Eigen::MatrixXd por = k.col(static_cast<Eigen::Index>(q));
        const auto s = conv.convert(por, concentration::ConcentrationQuantity::kPorosity);
        const Eigen::ArrayXd truth = 1.0 - info.packing_fraction * cd.truth[static_cast<std::size_t>(items[q].phantom)].array();
        ConcentrationPoint cp;
        cp.case_name = info.name;
        cp.phantom = labels[static_cast<std::size_t>(items[q].phantom)];
        cp.data_rule = items[q].rule;
        cp.model = model;
        cp.mean_porosity_error = por.mean() - truth.mean();
        cp.rms_porosity_error = std::sqrt((por.col(0).array() - truth).square().mean());
        cp.out_of_range = s.clamped();
        result.concentration.push_back(cp);
      }
    }
  }
}

}  // namespace ect::studies::internal
