#include "command_json.hpp"

#include <array>
#include <cmath>

namespace jamkit::apps {

namespace {

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
nlohmann::json stats_json(const std::array<network::WidthStatistics, 3>& s) {
  nlohmann::json j;
  const char* group[3] = {"weak", "strong", "all"};
  for (std::size_t q = 0; q < 3; ++q)
    j[group[q]] = {{"n", s[q].n}, {"mean", number(s[q].mean)}, {"standard_error", number(s[q].standard_error)},
                   {"median", number(s[q].median)}};
  return j;
}

nlohmann::json to_json(const network::VariantReport& v) {
  if (!v.computed) return {{"computed", false}, {"skipped_because", v.skipped_because}};
  return {{"computed", true}, {"equations", v.equations}, {"unknowns", v.unknowns}, {"rank", v.rank},
          {"indeterminacy", v.indeterminacy}, {"floppy_modes", v.floppy_modes},
          {"floppy_modes_total", v.floppy_modes_total}, {"trivial_modes", v.trivial_modes},
          {"counting_estimate", v.counting_estimate}, {"residual", number(v.residual)},
          {"rank_tolerance", number(v.tolerance_used)}, {"rank_tolerance_rule", v.tolerance_rule},
          {"build_s", number(v.build_s)}, {"rank_s", number(v.rank_s)}, {"termination", v.termination}};
}

}  // namespace

nlohmann::json rigidity_report_json(const network::RigidityReport& r) {
  return {{"n_particles", r.n_particles}, {"n_rattlers", r.n_rattlers}, {"n_nonrattlers", r.n_nonrattlers},
          {"n_contacts", r.n_contacts}, {"n_mobilized", r.n_mobilized}, {"friction", number(r.friction)},
          {"friction_source", r.friction_source}, {"z", number(r.z)}, {"z_iso", number(r.z_iso)},
          {"delta_z", number(r.delta_z)}, {"rattler_rule", r.rattler_rule},
          {"mobilized_threshold", r.mobilized_threshold}, {"rank_backend", r.rank_backend},
          {"total_s", r.total_s}, {"frictional", to_json(r.frictional)},
          {"frictionless", to_json(r.frictionless)}, {"mobilized", to_json(r.mobilized)}};
}

nlohmann::json indeterminacy_report_json(const network::IndeterminacyReport& r) {
  nlohmann::json ranges = nlohmann::json::array();
  for (const auto& c : r.ranges)
    ranges.push_back({{"contact", c.contact}, {"i", c.i}, {"j", c.j}, {"fn", c.fn_observed},
                      {"fn_min", number(c.fn_min)}, {"fn_max", number(c.fn_max)},
                      {"relative_min", number(c.relative_min)}, {"relative_max", number(c.relative_max)},
                      {"relative_width", number(c.relative_width)}, {"weak", c.weak},
                      {"status_min", c.status_min}, {"status_max", c.status_max},
                      {"iterations_min", c.iterations_min}, {"iterations_max", c.iterations_max},
                      {"seconds", number(c.seconds)}});
  return {
      {"n_particles", r.n_particles}, {"n_nonrattlers", r.n_nonrattlers},
      {"n_contacts", r.n_contacts}, {"friction", number(r.friction)}, {"friction_source", r.friction_source}, {"mean_fn", number(r.mean_fn)},
      {"rattler_rule", r.rattler_rule}, {"n_variables", r.n_variables}, {"n_equalities", r.n_equalities},
      {"n_dropped_equalities", r.n_dropped_equalities}, {"n_inequalities", r.n_inequalities},
      {"stress", {{"xx", number(r.stress_xx)}, {"yy", number(r.stress_yy)}, {"xy", number(r.stress_xy)}, {"yx", number(r.stress_yx)}}},
      {"observed_residual", number(r.observed_residual)}, {"observed_coulomb_excess", number(r.observed_coulomb_excess)},
      {"observed_distance", number(r.observed_distance)},
      {"observed_distance_equality", number(r.observed_distance_equality)},
      {"distance_method", r.distance_method}, {"distance_status", r.distance_status},
      {"projection_rounds", r.projection_rounds}, {"projection_added", r.projection_added},
      {"projection_s", number(r.projection_s)},
      {"observed_feasible", r.observed_feasible}, {"admissible_set_empty", r.admissible_set_empty},
      {"seed", r.seed}, {"n_requested", r.n_requested}, {"n_sampled", r.n_sampled}, {"n_failed", r.n_failed},
      {"n_weak", r.n_weak}, {"n_strong", r.n_strong},
      {"mean_relative_width_weak", number(r.mean_relative_width_weak)},
      {"mean_relative_width_strong", number(r.mean_relative_width_strong)},
      {"mean_relative_width", number(r.mean_relative_width)},
      {"relative_width_stats", stats_json(r.relative_width_stats)}, {"width_stats", stats_json(r.width_stats)},
      {"optimizer_tol", r.optimizer_tol},
      {"range_solver", r.range_solver}, {"lp_factor", r.lp_factor}, {"threads", r.threads}, {"analyse_s", number(r.analyse_s)},
      {"warm_start", r.warm_start}, {"build_s", number(r.build_s)}, {"distance_s", number(r.distance_s)},
      {"ranges_s", number(r.ranges_s)}, {"mean_range_s", number(r.mean_range_s)}, {"total_s", number(r.total_s)},
      {"total_iterations", r.total_iterations}, {"ranges", ranges}};
}

}  // namespace jamkit::apps
