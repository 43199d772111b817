// The Python module `jamkit` (docs/python.md): runs as numpy arrays, any packing of numpy
// arrays through the same analysis, rigidity, indeterminacy, fits and generate as the command.
//
//   import jamkit
//   run = jamkit.open_run("run.h5"); s = run[-1]            # s.x, s.fn, ... share s's memory
//   p = jamkit.Packing(lx=.., ly=.., x=.., y=.., radius=.., i=.., j=.., fn=.., ft=.., overlap=..)
//   d = jamkit.analyze(p, mu=0.5)                          # the keys of `jamkit analyze --json`
//
// Every result dict is made by the command's own JSON builders (apps/analysis_output.hpp,
// apps/command_json.hpp, apps/fit_json.hpp), so the keys and values are the CLI's. Bad input
// (core::InputError) is a ValueError with the command's one-line message; generate's failures
// (exit code 3 of the command) are jamkit.NotConverged, its interruption jamkit.Interrupted (a
// KeyboardInterrupt).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "analysis_output.hpp"
#include "command_json.hpp"
#include "fit_json.hpp"
#include "output_path.hpp"
#include "packing_input.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/lammps_dump.hpp"
#include "jamkit/core/packing.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/version.hpp"
#include "jamkit/engine/protocol.hpp"
#include "jamkit/engine/threads.hpp"
#include "jamkit/network/analysis.hpp"
#include "jamkit/network/fits.hpp"
#include "jamkit/network/force_network.hpp"
#include "jamkit/network/indeterminacy.hpp"
#include "jamkit/network/rigidity.hpp"

namespace py = pybind11;
using namespace jamkit;

namespace {

constexpr const char* kPackingSource = "Packing";  // names a packing of numpy arrays in messages

// A packing as Python sees it: the core::Packing whose vectors and contact records the arrays
// view, and for a stored state (or a LAMMPS snapshot) where it came from.
struct PackingData {
  core::Packing packing;
  std::string source = kPackingSource;  // run file, LAMMPS contacts dump, or "Packing"
  std::int64_t state = -1;              // index in the run; -1 otherwise
  std::string scene_text;               // the run's scene (mu from contact.friction)
  std::optional<core::StateInfo> info;  // a stored state's record
  nlohmann::ordered_json lammps;        // the LAMMPS keys of `jamkit analyze` (object or null)
  double mu = core::kNaN;               // read_lammps(mu=): used as `--mu` is with LAMMPS input
  virtual ~PackingData() = default;
};
struct StateData : PackingData {};

py::handle g_not_converged, g_interrupted;  // owned by the module (its attributes)

// ---- JSON -> Python ----------------------------------------------------------------------
template <class Json>
py::object to_python(const Json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.template get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.template get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.template get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.template get<double>());
    case nlohmann::json::value_t::string: return py::str(j.template get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& v : j) l.append(to_python(v));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_python(it.value());
      return d;
    }
    default: return py::none();
  }
}

// ---- arrays -----------------------------------------------------------------------------
// A read-only 1-D view of n values at `ptr`, `stride` bytes apart, kept alive by `owner`.
template <class T>
py::array view(py::handle owner, const T* ptr, std::size_t n, std::size_t stride = sizeof(T)) {
  if (n == 0) return py::array_t<T>(0);
  py::array a(py::dtype::of<T>(), {static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(stride)}, ptr, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::object optional_view(py::handle owner, const std::vector<double>& v) {
  if (v.empty()) return py::none();
  return view(owner, v.data(), v.size());
}

[[noreturn]] void bad(const std::string& field, const std::string& value, const std::string& rule) {
  throw core::InputError(kPackingSource, 0, field, value, rule);
}

py::array one_dimensional(py::handle obj, const std::string& name) {
  py::array a = py::array::ensure(obj);
  if (!a) bad(name, std::string(py::str(py::type::of(obj).attr("__name__"))), "not an array of numbers");
  if (a.ndim() != 1) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    bad(name, "shape " + shape + (a.ndim() == 1 ? ",)" : ")"), "must be one-dimensional");
  }
  return a;
}

std::vector<double> doubles(py::handle obj, const std::string& name) {
  py::array a = one_dimensional(obj, name);
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    bad(name, fmt::format("dtype {}", std::string(py::str(a.dtype()))), "must be a real number array");
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  return std::vector<double>(d.data(), d.data() + d.size());
}

// Contact indices: an integer array (a float array is refused, never truncated, as the run
// file reader does), each within int32.
std::vector<std::int64_t> indices(py::handle obj, const std::string& name) {
  py::array a = one_dimensional(obj, name);
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u')
    bad(name, fmt::format("dtype {}", std::string(py::str(a.dtype()))), "must be an integer array (particle indices)");
  auto d = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<std::int64_t> v(d.data(), d.data() + d.size());
  return v;
}

// The run reader's construction of a packing (core/src/run_store.cpp, read_state), from
// arrays: the same lengths check, validate_packing without stored branch vectors, then branch
// vectors from the positions (minimum image).
std::shared_ptr<PackingData> make_packing(double lx, double ly, py::object x, py::object y, py::object radius,
                                          py::object i, py::object j, py::object fn, py::object ft,
                                          py::object overlap, py::object angle, std::optional<double> friction) {
  auto d = std::make_shared<PackingData>();
  core::Packing& p = d->packing;
  p.box = {lx, ly};
  p.x = doubles(x, "x");
  p.y = doubles(y, "y");
  p.radius = doubles(radius, "radius");
  p.angle = angle.is_none() ? std::vector<double>(p.x.size(), 0.0) : doubles(angle, "angle");
  const auto ci = indices(i, "contacts/i"), cj = indices(j, "contacts/j");
  const auto cfn = doubles(fn, "contacts/fn"), cft = doubles(ft, "contacts/ft"), cov = doubles(overlap, "contacts/overlap");
  const std::size_t nc = ci.size();
  for (auto [name, n] : {std::pair{"j", cj.size()}, std::pair{"fn", cfn.size()}, std::pair{"ft", cft.size()},
                         std::pair{"overlap", cov.size()}})
    if (n != nc)
      bad(fmt::format("contacts/{}", name), fmt::format("{} entries", n),
          fmt::format("expected {} (as many as contacts/i)", nc));
  p.contacts.resize(nc);
  for (std::size_t q = 0; q < nc; ++q) {
    for (auto [name, idx] : {std::pair{"i", ci[q]}, std::pair{"j", cj[q]}})
      if (idx < 0 || idx > std::numeric_limits<std::int32_t>::max())  // the rest: validate_packing
        bad(fmt::format("contacts/{}[{}]", name, q), std::to_string(idx),
            fmt::format("particle index out of range [0, {})", p.x.size()));
    core::Contact& c = p.contacts[q];
    c.i = static_cast<std::int32_t>(ci[q]);
    c.j = static_cast<std::int32_t>(cj[q]);
    c.fn = cfn[q], c.ft = cft[q], c.overlap = cov[q];
  }
  p.friction = friction ? *friction : core::kNaN;
  core::validate_packing(p, kPackingSource, {.check_branch = false});
  for (auto& c : p.contacts) {
    const core::Vec2 b = p.box.minimum_image(p.x[c.j] - p.x[c.i], p.y[c.j] - p.y[c.i]);
    c.branch_x = b.x, c.branch_y = b.y;
  }
  return d;
}

double nan_if_none(const std::optional<double>& v) { return v ? *v : core::kNaN; }

double check_mu(const std::optional<double>& mu) {
  if (mu && !(std::isfinite(*mu) && *mu >= 0.0))
    throw core::InputError("", 0, "mu", core::format_value(*mu), "must be finite and >= 0");
  return nan_if_none(mu);
}

// mu= of a call, else the mu= a LAMMPS snapshot was read with (the command's --mu).
std::optional<double> mu_of(const PackingData& d, const std::optional<double>& mu) {
  if (mu) return mu;
  if (!std::isnan(d.mu)) return d.mu;
  return std::nullopt;
}

network::BinVariance parse_weights(const std::string& w) {
  if (w == "mighell") return network::BinVariance::mighell;
  if (w == "observed") return network::BinVariance::observed;
  throw core::InputError("", 0, "fit_weights", w, "must be mighell or observed");
}

apps::PackingInput input_of(const PackingData& d) {
  apps::PackingInput in;  // only the keys naming the input (input_json); no packing copied
  in.source = d.source;
  in.state = d.state;
  if (d.lammps.is_object()) {
    in.lammps_atoms = d.lammps.at("lammps_atoms").get<std::string>();
    in.lammps_timestep = d.lammps.at("lammps_timestep").get<std::int64_t>();
  }
  return in;
}

// ---- analyze, rigidity, indeterminacy, fits ---------------------------------------------
py::dict analyze(const std::shared_ptr<PackingData>& d, std::optional<double> mu, bool rigidity,
                 double mobilized_threshold, int rattler_min_contacts, int bins, int log_bins, double log_min,
                 int eta_bins, bool fits, int fit_bins, int bootstrap, const std::string& fit_weights,
                 std::uint64_t fit_seed) {
  network::NetworkOptions net;
  net.mobilized_threshold = mobilized_threshold;
  net.rattler_min_contacts = rattler_min_contacts;
  network::AnalysisOptions opt;
  opt.lin_bins = bins, opt.log_bins = log_bins, opt.log_min = log_min, opt.eta_bins = eta_bins;
  opt.fits = fits;
  opt.fit.bins = fit_bins;
  opt.fit.bootstrap_resamples = bootstrap;
  opt.fit.variance = parse_weights(fit_weights);
  opt.fit.seed = fit_seed;
  const double m = check_mu(mu_of(*d, mu));
  net.validate();
  opt.validate();
  const network::RigidityOptions rig;
  nlohmann::ordered_json j;
  {
    py::gil_scoped_release release;
    const std::string where = d->state >= 0 ? fmt::format("{}:/states/{}", d->source, d->state) : d->source;
    j = apps::analyze_state(d->packing, d->info ? &*d->info : nullptr, d->source, d->state, where, d->scene_text,
                            net, opt, m, rigidity ? &rig : nullptr);
  }
  if (d->lammps.is_object())
    for (auto it = d->lammps.begin(); it != d->lammps.end(); ++it) j[it.key()] = it.value();
  return to_python(j);
}

py::dict rigidity(const std::shared_ptr<PackingData>& d, std::optional<double> mu, std::optional<double> rank_tol,
                  double mobilized_threshold, int rattler_min_contacts, const std::string& backend) {
  network::NetworkOptions no;  // as `jamkit rigidity` (apps/cmd_rigidity.cpp): mu or the state's own
  mu = mu_of(*d, mu);
  no.friction = check_mu(mu);
  if (mu) no.friction_source = "--mu";
  no.mobilized_threshold = mobilized_threshold;
  no.rattler_min_contacts = rattler_min_contacts;
  network::RigidityOptions opt;
  opt.rank.tolerance = rank_tol ? *rank_tol : -1.0;
  if (backend != "sparse_qr" && backend != "dense_svd")
    throw core::InputError("", 0, "backend", backend, "must be sparse_qr or dense_svd");
  opt.rank.backend = backend == "dense_svd" ? solvers::RankBackend::dense_svd : solvers::RankBackend::sparse_qr;
  no.validate();
  opt.validate();
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    j = apps::rigidity_report_json(network::analyze_rigidity(network::build_force_network(d->packing, no), opt));
    j.update(apps::input_json(input_of(*d)));
  }
  return to_python(j);
}

py::dict indeterminacy(const std::shared_ptr<PackingData>& d, std::optional<double> mu, py::object contacts,
                       std::uint64_t seed, const std::string& solver, const std::string& factor, int threads,
                       std::optional<double> tol, bool warm_start, int rattler_min_contacts) {
  network::IndeterminacyOptions opt;  // as `jamkit indeterminacy` (apps/cmd_indeterminacy.cpp)
  // contacts: how many to sample (an int, -1: all) or exactly which (indices into the contacts)
  if (py::isinstance<py::int_>(contacts)) {
    opt.contacts = contacts.cast<std::int64_t>();
  } else {
    for (py::handle c : py::iter(contacts)) {
      if (!py::isinstance<py::int_>(c))
        throw core::InputError("indeterminacy", 0, "contacts", py::str(c).cast<std::string>(),
                               "must be a contact index (an int) or a count");
      opt.contact_list.push_back(c.cast<std::int64_t>());
    }
    if (opt.contact_list.empty())
      throw core::InputError("indeterminacy", 0, "contacts", "[]", "an empty list: give indices or a count");
  }
  opt.seed = seed;
  network::NetworkOptions no;
  mu = mu_of(*d, mu);
  no.friction = check_mu(mu);
  if (mu) no.friction_source = "--mu";
  no.rattler_min_contacts = rattler_min_contacts;
  opt.range_solver = network::parse_range_solver(solver);
  opt.lp.backend = solvers::parse_lp_backend(factor);
  if (tol) (opt.range_solver == network::RangeSolver::ipm ? opt.lp.tol : opt.optimizer.tol) = *tol;
  opt.threads = threads;
  opt.optimizer.warm_start = warm_start;
  if (std::isnan(no.friction) && std::isnan(d->packing.friction))
    throw core::InputError(d->source, 0, "friction", "nan", "not recorded: give mu=");
  no.validate();
  opt.validate();
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    j = apps::indeterminacy_report_json(network::analyze_indeterminacy(network::build_force_network(d->packing, no), opt));
    j.update(apps::input_json(input_of(*d)));
  }
  return to_python(j);
}

network::FitOptions fit_options(int bins, int bootstrap, const std::string& fit_weights, std::uint64_t seed) {
  network::FitOptions o;
  o.bins = bins;
  o.bootstrap_resamples = bootstrap;
  o.variance = parse_weights(fit_weights);
  o.seed = seed;
  o.validate();
  return o;
}

// One sample of forces fitted as `jamkit analyze` fits it: `fit` the network fit, `add` the
// command's JSON of its result (fit_json.hpp), so the dict has the command's keys.
template <class Fit, class Add>
py::dict fit_samples(py::handle samples, int bins, int bootstrap, const std::string& fit_weights, std::uint64_t seed,
                     Fit fit, Add add) {
  const network::FitOptions o = fit_options(bins, bootstrap, fit_weights, seed);
  const std::vector<double> f = doubles(samples, "samples");
  nlohmann::ordered_json j;
  {
    py::gil_scoped_release release;
    j["fit_weights"] = network::to_string(o.variance);
    add(j, fit(f, o));
  }
  return to_python(j);
}

py::dict fit_fn(py::handle samples, int bins, int bootstrap, const std::string& fit_weights, std::uint64_t seed) {
  return fit_samples(
      samples, bins, bootstrap, fit_weights, seed,
      [](const std::vector<double>& f, const network::FitOptions& o) { return network::fit_normal_forces(f, o); },
      [](nlohmann::ordered_json& j, const auto& r) { apps::add_fn_fit_json(j, r); });
}

py::dict fit_ft(py::handle samples, int bins, int bootstrap, const std::string& fit_weights, std::uint64_t seed) {
  return fit_samples(
      samples, bins, bootstrap, fit_weights, seed,
      [](const std::vector<double>& f, const network::FitOptions& o) { return network::fit_tangential_forces(f, o); },
      [](nlohmann::ordered_json& j, const auto& r) { apps::add_ft_fit_json(j, r); });
}

// ---- runs -------------------------------------------------------------------------------
struct Run {
  std::shared_ptr<core::RunReader> reader;
  std::string scene_text;
};

std::shared_ptr<StateData> state_of(const std::string& source, std::int64_t k, const std::string& scene_text,
                                    core::StoredState s) {
  auto d = std::make_shared<StateData>();
  d->packing = std::move(s.packing);
  d->info = std::move(s.info);
  d->source = source;
  d->state = k;
  d->scene_text = scene_text;
  return d;
}

std::shared_ptr<StateData> read_state(const Run& r, std::int64_t k) {
  const auto n = static_cast<std::int64_t>(r.reader->n_states());
  if (k < 0) k += n;
  if (k < 0 || k >= n) throw py::index_error(fmt::format("state {} of a run holding {} states", k, n));
  core::StoredState s;
  {
    py::gil_scoped_release release;
    s = r.reader->read_state(static_cast<std::size_t>(k));
  }
  return state_of(r.reader->path(), k, r.scene_text, std::move(s));
}

py::object info_dict(const core::StateInfo& in) {
  nlohmann::ordered_json j;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  auto cnt = [](std::int64_t v) { return v >= 0 ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  j["mean_overlap"] = num(in.mean_overlap);
  j["packing_fraction"] = num(in.packing_fraction);
  j["max_residual"] = num(in.max_residual);
  j["max_torque_residual"] = num(in.max_torque_residual);
  j["tol"] = num(in.tol);
  j["mean_fn"] = num(in.mean_fn);
  j["steps"] = cnt(in.steps);
  j["total_steps"] = cnt(in.total_steps);
  j["wall_s"] = num(in.wall_s);
  j["total_wall_s"] = num(in.total_wall_s);
  j["termination"] = in.termination.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(in.termination);
  for (const auto& [k, v] : in.extra) j[k] = num(v);
  return to_python(j);
}

// ---- generate ---------------------------------------------------------------------------
std::string toml_key(const std::string& k) {
  bool bare = !k.empty();
  for (char c : k)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) bare = false;
  if (bare) return k;
  return nlohmann::json(k).dump();  // a JSON string is a TOML basic string
}

std::string toml_value(py::handle v, const std::string& key) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return std::string(py::str(v));
  if (py::isinstance<py::float_>(v)) {
    const double x = v.cast<double>();
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    std::string s = py::repr(v);  // shortest text that reads back as x
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";
    return s;
  }
  if (py::isinstance<py::str>(v)) return nlohmann::json(v.cast<std::string>()).dump();
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string s = "[";
    bool first = true;
    for (py::handle e : v) {
      s += (first ? "" : ", ") + toml_value(e, key);
      first = false;
    }
    return s + "]";
  }
  throw core::InputError("scene dict", 0, key, std::string(py::str(py::type::of(v).attr("__name__"))),
                         "not a TOML value (bool, int, float, str or a list of them)");
}

void toml_table(py::dict t, const std::string& name, std::string& out) {
  std::vector<std::pair<std::string, py::dict>> sub;
  std::string body;
  for (auto [k, v] : t) {
    const std::string key = py::str(k);
    const std::string full = name.empty() ? key : name + "." + key;
    if (py::isinstance<py::dict>(v)) sub.emplace_back(full, py::reinterpret_borrow<py::dict>(v));
    else body += toml_key(key) + " = " + toml_value(v, full) + "\n";
  }
  if (!name.empty()) out += "[" + name + "]\n";
  out += body;
  for (auto& [n, d] : sub) toml_table(d, n, out);
}

// The TOML text of a dict of the scene's tables ({"system": {"n_particles": 200}, ...}).
std::string scene_toml(py::dict scene) {
  std::string out = "# scene given to jamkit.generate as a dict\n";
  toml_table(scene, "", out);
  return out;
}

std::atomic<std::atomic<bool>*> g_active_stop{nullptr};
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) {
  g_signal = sig;
  if (std::atomic<bool>* s = g_active_stop.load()) s->store(true);
}

// SIGINT and SIGTERM stop the run after the state being written (as `jamkit generate`); the
// interpreter's own handlers come back when the run ends. Only from the main thread, where
// Python handles signals.
struct SignalScope {
  bool active = false;
  struct sigaction old_int {}, old_term {};
  explicit SignalScope(std::atomic<bool>* stop) {
    py::module_ threading = py::module_::import("threading");
    if (!threading.attr("current_thread")().is(threading.attr("main_thread")())) return;
    g_signal = 0;
    g_active_stop.store(stop);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    active = true;
  }
  ~SignalScope() {
    if (!active) return;
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    g_active_stop.store(nullptr);
  }
};

py::dict report_dict(const engine::GenerateReport& r, const std::string& path, int max_threads) {
  nlohmann::ordered_json j;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  j["path"] = path;
  j["termination"] = core::to_string(r.termination);
  j["failure"] = r.failure.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.failure);
  j["states_stored"] = r.states_stored;
  j["states_total"] = r.states_total;
  j["relaxations"] = r.relaxations;
  j["rejected_steps"] = r.rejected_steps;
  j["md_steps"] = r.md_steps;
  j["max_steps_states"] = r.max_steps_states;
  j["max_residual"] = num(r.max_residual);
  j["final_mean_overlap"] = num(r.final_mean_overlap);
  j["dt"] = num(r.dt);
  j["wall_s"] = num(r.wall_s);
  j["relax_s"] = num(r.relax_s);
  j["write_s"] = num(r.write_s);
  j["rebuilds"] = r.rebuilds;
  j["rebuild_s"] = num(r.rebuild_s);
  j["search_relaxations"] = r.search_relaxations;
  j["search_md_steps"] = r.search_md_steps;
  j["search_s"] = num(r.search_s);
  j["above_relaxations"] = r.above_relaxations;
  j["above_md_steps"] = r.above_md_steps;
  j["above_s"] = num(r.above_s);
  j["tol_given"] = num(r.tol_given);
  j["tol_used"] = num(r.tol_used);
  j["relaxer"] = r.relaxer;
  j["threads_given"] = r.threads_given;
  j["max_threads"] = max_threads;
  j["threads_used"] = r.threads_used;
  j["summary"] = r.brief();
  return to_python(j);
}

[[noreturn]] void raise_with_report(py::handle type, const std::string& message, const py::dict& report) {
  py::object e = type(message);
  e.attr("report") = report;
  PyErr_SetObject(type.ptr(), e.ptr());
  throw py::error_already_set();
}

py::dict generate(py::object scene_arg, py::object out_arg, int threads, py::object on_state, bool force) {
  const std::string out = py::str(py::module_::import("os").attr("fspath")(out_arg));
  // The scene: a path (read as `jamkit generate` reads it) or a dict of its tables.
  core::Scene scene;
  std::string scene_path;
  if (py::isinstance<py::dict>(scene_arg)) {
    scene = core::parse_scene(scene_toml(py::reinterpret_borrow<py::dict>(scene_arg)), "scene dict");
  } else {
    scene_path = py::str(py::module_::import("os").attr("fspath")(scene_arg));
    scene = core::load_scene(scene_path);
  }
  if (!on_state.is_none() && !PyCallable_Check(on_state.ptr())) throw py::type_error("on_state must be callable");
  if (threads < 0) throw core::InputError("", 0, "threads", std::to_string(threads), "must be >= 0");
  apps::check_output(out, "-o", {{scene_path, "the scene file"}, {scene.start.from, "start.from of the scene"}},
                     apps::Existing::needs_force, force);
  const int max_threads = engine::set_max_threads(threads);

  std::atomic<bool> stop{false};
  std::optional<py::error_already_set> callback_error;  // destroyed with the GIL held (below)
  engine::GenerateOptions go;
  go.stop = &stop;
  go.threads_given = threads;
  go.on_state = [&](std::size_t k, const core::Packing& p, const core::StateInfo& in) {
    if (on_state.is_none() || stop.load()) return;
    py::gil_scoped_acquire acquire;
    try {
      core::StoredState s{p, in};
      on_state(state_of(out, static_cast<std::int64_t>(k), scene.text, std::move(s)));
    } catch (py::error_already_set& e) {
      callback_error.emplace(std::move(e));
      stop.store(true);
    }
  };
  engine::GenerateReport r;
  {
    SignalScope signals(&stop);
    py::gil_scoped_release release;
    engine::GenerateStart start = engine::GenerateStart::from_scene(scene);
    core::RunWriter writer = core::RunWriter::create(out, scene.text, core::Provenance::current(scene.system.seed),
                                                     force ? core::IfExists::replace : core::IfExists::refuse);
    r = engine::generate(scene, writer, std::move(start), go);
  }  // the writer's lock released, the interpreter's signal handlers back
  if (callback_error) {
    py::error_already_set e = std::move(*callback_error);
    callback_error.reset();
    throw e;
  }
  const py::dict report = report_dict(r, out, max_threads);
  if (r.termination == core::Termination::interrupted)
    raise_with_report(g_interrupted,
                      fmt::format("interrupted after {} stored states; continue with: jamkit generate --resume {}",
                                  r.states_total, out),
                      report);
  if (!r.failure.empty()) raise_with_report(g_not_converged, fmt::format("{} ({}) -> {}", r.failure, core::to_string(r.termination), out), report);
  if (r.max_steps_states > 0)
    raise_with_report(g_not_converged,
                      fmt::format("{} stored states hit protocol.max_relax_steps = {} before reaching tol",
                                  r.max_steps_states, scene.protocol.max_relax_steps),
                      report);
  if (r.termination == core::Termination::max_states)
    raise_with_report(g_not_converged,
                      fmt::format("stopped at protocol.max_states = {} before the target <xi_n>", scene.protocol.max_states),
                      report);
  return report;
}

std::shared_ptr<PackingData> read_lammps(py::object atoms_arg, py::object contacts_arg,
                                         const std::string& contact_columns, std::optional<double> mu) {
  py::object fspath = py::module_::import("os").attr("fspath");
  const std::string atoms = py::str(fspath(atoms_arg)), contacts = py::str(fspath(contacts_arg));
  const core::LammpsContactColumns columns = core::LammpsContactColumns::parse(contact_columns, "contact_columns");
  const double m = check_mu(mu);
  auto d = std::make_shared<PackingData>();
  core::LammpsImport imp;
  {
    py::gil_scoped_release release;
    imp = core::read_lammps_dumps(atoms, contacts, columns);
  }
  d->packing = std::move(imp.packing);
  d->packing.friction = m;  // as read_lammps_input does (apps/packing_input.cpp)
  d->mu = m;
  d->source = contacts;
  // The keys `jamkit analyze --lammps-*` adds (apps/cmd_analyze.cpp).
  d->lammps = nlohmann::ordered_json::object();
  d->lammps["lammps_atoms"] = atoms;
  d->lammps["lammps_timestep"] = imp.timestep;
  d->lammps["lammps_contact_columns"] = columns.to_string();
  d->lammps["lammps_contact_rows"] = imp.n_contact_rows;
  d->lammps["lammps_max_dist_mismatch"] = std::isfinite(imp.max_dist_mismatch)
                                              ? nlohmann::ordered_json(imp.max_dist_mismatch)
                                              : nlohmann::ordered_json(nullptr);
  return d;
}

}  // namespace

PYBIND11_MODULE(jamkit, m) {
  m.doc() = "jamkit: jammed frictional-disk packings — runs as numpy arrays, the contact-network analysis, "
            "rigidity, indeterminacy, fits and generate (docs/python.md)";
  m.attr("__version__") = kVersion;
  m.attr("git_hash") = kGitHash;

  g_not_converged = py::exception<std::runtime_error>(m, "NotConverged", PyExc_RuntimeError).ptr();
  g_interrupted = py::exception<std::runtime_error>(m, "Interrupted", PyExc_KeyboardInterrupt).ptr();
  py::register_local_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const core::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  const network::NetworkOptions net0;
  const network::AnalysisOptions opt0;
  const network::IndeterminacyOptions ind0;

  py::class_<PackingData, std::shared_ptr<PackingData>> packing(m, "Packing", R"(A packing of disks in a periodic box.

Packing(lx=, ly=, x=, y=, radius=, i=, j=, fn=, ft=, overlap=, angle=None, friction=None)
builds one from arrays (copied once into jamkit's own layout) with the sign conventions of
docs/run-file.md: contact (i, j), n the unit vector from i to j (minimum image), t = z x n, the
force on i is -fn n + ft t. It is validated as the file readers validate (ValueError naming the
array, the index and the value). The attributes are read-only numpy views of the packing.)");
  packing
      .def(py::init(&make_packing), py::kw_only(), py::arg("lx"), py::arg("ly"), py::arg("x"), py::arg("y"),
           py::arg("radius"), py::arg("i"), py::arg("j"), py::arg("fn"), py::arg("ft"), py::arg("overlap"),
           py::arg("angle") = py::none(), py::arg("friction") = py::none())
      .def_property_readonly("lx", [](const PackingData& d) { return d.packing.box.lx; })
      .def_property_readonly("ly", [](const PackingData& d) { return d.packing.box.ly; })
      .def_property_readonly("n_particles", [](const PackingData& d) { return d.packing.size(); })
      .def_property_readonly("n_contacts", [](const PackingData& d) { return d.packing.contacts.size(); })
      .def_property_readonly("friction", [](const PackingData& d) -> py::object {
        if (std::isnan(d.packing.friction)) return py::none();
        return py::float_(d.packing.friction);
      })
      .def_property_readonly("source", [](const PackingData& d) { return d.source; })
      .def_property_readonly("x", [](py::object s) { auto& p = s.cast<PackingData&>().packing; return view(s, p.x.data(), p.x.size()); })
      .def_property_readonly("y", [](py::object s) { auto& p = s.cast<PackingData&>().packing; return view(s, p.y.data(), p.y.size()); })
      .def_property_readonly("radius", [](py::object s) { auto& p = s.cast<PackingData&>().packing; return view(s, p.radius.data(), p.radius.size()); })
      .def_property_readonly("angle", [](py::object s) { auto& p = s.cast<PackingData&>().packing; return view(s, p.angle.data(), p.angle.size()); })
      .def_property_readonly("vx", [](py::object s) { return optional_view(s, s.cast<PackingData&>().packing.vx); })
      .def_property_readonly("vy", [](py::object s) { return optional_view(s, s.cast<PackingData&>().packing.vy); })
      .def_property_readonly("omega", [](py::object s) { return optional_view(s, s.cast<PackingData&>().packing.omega); })
#define JAMKIT_CONTACT_VIEW(field, type)                                                              \
  .def_property_readonly(#field, [](py::object s) {                                                 \
    const auto& c = s.cast<PackingData&>().packing.contacts;                                        \
    return view<type>(s, c.empty() ? nullptr : &c[0].field, c.size(), sizeof(core::Contact));       \
  })
      JAMKIT_CONTACT_VIEW(i, std::int32_t)
      JAMKIT_CONTACT_VIEW(j, std::int32_t)
      JAMKIT_CONTACT_VIEW(fn, double)
      JAMKIT_CONTACT_VIEW(ft, double)
      JAMKIT_CONTACT_VIEW(overlap, double)
      JAMKIT_CONTACT_VIEW(branch_x, double)
      JAMKIT_CONTACT_VIEW(branch_y, double)
      JAMKIT_CONTACT_VIEW(spring, double)
#undef JAMKIT_CONTACT_VIEW
      .def_property_readonly("mean_overlap", [](const PackingData& d) {
        return d.info && std::isfinite(d.info->mean_overlap) ? d.info->mean_overlap : d.packing.mean_overlap();
      })
      .def_property_readonly("packing_fraction", [](const PackingData& d) {
        return d.info && std::isfinite(d.info->packing_fraction) ? d.info->packing_fraction : d.packing.packing_fraction();
      })
      .def("__repr__", [](const PackingData& d) {
        return fmt::format("<jamkit.{} {} N={} Nc={} box {} x {}>", d.info ? "State" : "Packing",
                           d.state >= 0 ? fmt::format("{}:/states/{}", d.source, d.state) : d.source,
                           d.packing.size(), d.packing.contacts.size(), d.packing.box.lx, d.packing.box.ly);
      });

  py::class_<StateData, PackingData, std::shared_ptr<StateData>>(m, "State", R"(A stored state of a run (a Packing).

Adds the run's record: index, max_residual, tol, info (every stored attribute); mean_overlap and
packing_fraction are the stored ones.)")
      .def_property_readonly("index", [](const StateData& d) { return d.state; })
      .def_property_readonly("max_residual", [](const StateData& d) { return d.info->max_residual; })
      .def_property_readonly("tol", [](const StateData& d) { return d.info->tol; })
      .def_property_readonly("info", [](const StateData& d) { return info_dict(*d.info); });

  py::class_<Run>(m, "Run", "A run file opened for reading (jamkit.open_run): scene, provenance, states.")
      .def_property_readonly("path", [](const Run& r) { return r.reader->path(); })
      .def_property_readonly("scene", [](const Run& r) { return r.scene_text; })
      .def_property_readonly("provenance", [](const Run& r) -> py::object {
        const auto p = r.reader->provenance();
        if (!p) return py::none();
        py::dict d;
        d["version"] = p->version;
        d["git_hash"] = p->git_hash;
        d["seed"] = p->seed;
        d["units"] = p->units;
        return d;
      })
      .def("__len__", [](const Run& r) { return r.reader->n_states(); })
      .def("__getitem__", &read_state, py::arg("k"))
      .def("state", &read_state, py::arg("k"), "State k (negative: from the end)")
      .def_property_readonly("states", [](const Run& r) {
        py::list l;
        for (std::size_t k = 0; k < r.reader->n_states(); ++k) l.append(read_state(r, static_cast<std::int64_t>(k)));
        return l;
      }, "Every state, read now")
      .def("__repr__", [](const Run& r) { return fmt::format("<jamkit.Run {} ({} states)>", r.reader->path(), r.reader->n_states()); });

  m.def("open_run", [](py::object path) {
    const std::string p = py::str(py::module_::import("os").attr("fspath")(path));
    Run r;
    {
      py::gil_scoped_release release;
      r.reader = std::make_shared<core::RunReader>(p);
      r.scene_text = r.reader->scene_text();
    }
    return r;
  }, py::arg("path"), "Opens a run file (docs/run-file.md); no lock is taken, nothing is written.");

  m.def("read_lammps", &read_lammps, py::arg("atoms"), py::arg("contacts"), py::kw_only(),
        py::arg("contact_columns") = core::LammpsContactColumns{}.to_string(), py::arg("mu") = py::none(),
        "A LAMMPS snapshot (atom dump + local dump of the contacts, docs/lammps.md) as a Packing.");

  m.def("analyze", &analyze, py::arg("packing"), py::kw_only(), py::arg("mu") = py::none(),
        py::arg("rigidity") = false, py::arg("mobilized_threshold") = net0.mobilized_threshold,
        py::arg("rattler_min_contacts") = net0.rattler_min_contacts, py::arg("bins") = opt0.lin_bins,
        py::arg("log_bins") = opt0.log_bins, py::arg("log_min") = opt0.log_min, py::arg("eta_bins") = opt0.eta_bins,
        py::arg("fits") = opt0.fits, py::arg("fit_bins") = opt0.fit.bins,
        py::arg("bootstrap") = opt0.fit.bootstrap_resamples, py::arg("fit_weights") = "mighell",
        py::arg("fit_seed") = opt0.fit.seed,
        "The state object of `jamkit analyze --json` (docs/analysis-output.md); options as the flags.");
  m.def("rigidity", &rigidity, py::arg("packing"), py::kw_only(), py::arg("mu") = py::none(),
        py::arg("rank_tol") = py::none(), py::arg("mobilized_threshold") = 0.99, py::arg("rattler_min_contacts") = 0,
        py::arg("backend") = "sparse_qr", "The object of `jamkit rigidity --json` (docs/rigidity.md).");
  m.def("indeterminacy", &indeterminacy, py::arg("packing"), py::kw_only(), py::arg("mu") = py::none(),
        py::arg("contacts") = py::int_(ind0.contacts), py::arg("seed") = ind0.seed, py::arg("solver") = "ipm",
        py::arg("factor") = "supernodal", py::arg("threads") = ind0.threads, py::arg("tol") = py::none(),
        py::arg("warm_start") = false, py::arg("rattler_min_contacts") = 0,
        "The object of `jamkit indeterminacy --json` (docs/rigidity.md): contacts = how many to sample (-1: all), "
        "or a list of contact indices (exactly those).");
  const network::FitOptions fit0;
  m.def("fit_fn", &fit_fn, py::arg("samples"), py::kw_only(), py::arg("bins") = fit0.bins,
        py::arg("bootstrap") = fit0.bootstrap_resamples, py::arg("fit_weights") = "mighell", py::arg("seed") = fit0.seed,
        "Fits of P(f~n) to normalized forces f~n = fn/<fn> (docs/fits.md): fit_fn, fit_fn_exp, fit_fn_gauss.");
  m.def("fit_ft", &fit_ft, py::arg("samples"), py::kw_only(), py::arg("bins") = fit0.bins,
        py::arg("bootstrap") = fit0.bootstrap_resamples, py::arg("fit_weights") = "mighell", py::arg("seed") = fit0.seed,
        "Fit of P(f~t) to normalized |ft| / <|ft|> (docs/fits.md): fit_ft.");
  m.def("fn_density", [](py::dict fit, py::object f) {
    network::FnParameters q;
    for (auto [name, v] : {std::pair{"nu", &q.nu}, std::pair{"b", &q.b}, std::pair{"w", &q.w},
                           std::pair{"delta", &q.delta}, std::pair{"N", &q.N}}) {
      if (!fit.contains(name) || fit[name].is_none())
        throw core::InputError("", 0, std::string("fit.") + name, "None", "the fit has no value (not converged?)");
      *v = fit[name].cast<double>();
    }
    const std::vector<double> x = doubles(f, "f");
    py::array_t<double> out(static_cast<py::ssize_t>(x.size()));
    auto o = out.mutable_unchecked<1>();
    for (std::size_t k = 0; k < x.size(); ++k) o(static_cast<py::ssize_t>(k)) = network::fn_density(q, x[k]);
    return out;
  }, py::arg("fit"), py::arg("f"),
        "The fitted P(f~n) = f^nu exp(-|(f - b)/w|^delta) / N at f (fit: a fit_fn / fit_fn_exp / fit_fn_gauss dict).");
  m.def("generate", &generate, py::arg("scene"), py::arg("out"), py::kw_only(), py::arg("threads") = 0,
        py::arg("on_state") = py::none(), py::arg("force") = false,
        "Runs the compression protocol as `jamkit generate SCENE -o OUT` (docs/python.md).");
  m.def("scene_toml", [](py::dict d) { return scene_toml(d); }, py::arg("scene"),
        "The TOML text generate() writes for a dict scene.");
}
