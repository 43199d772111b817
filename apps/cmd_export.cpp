// jamkit export lammps SCENE.toml -o DIR
// Writes the scene's protocol as a LAMMPS input (DIR/in.jamkit), the packing jamkit's engine
// starts from (DIR/init.data: the random placement for the scene's seed, or start.from; the
// script relaxes it and continues the grid from a jammed one), the scene text (DIR/scene.toml, read back by
// `jamkit import lammps`) and DIR/README (how to run it). What the script does and where it
// differs from jamkit's engine: docs/lammps.md, "Running a jamkit scene on LAMMPS".
// Scene keys LAMMPS cannot honour are refused (exit 2, naming the key); nothing is written
// then. DIR must not exist or be empty; it appears complete or not at all (written as a
// temporary sibling directory, renamed into place).
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>
#include <string>

#include <fmt/format.h>

#include "commands.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/placement.hpp"
#include "jamkit/engine/protocol.hpp"
#include "jamkit/engine/relax.hpp"
#include "jamkit/version.hpp"

namespace jamkit::apps {

namespace fs = std::filesystem;

namespace {

// LAMMPS 29Sep2021 formulas have no two-argument max/min: (a>b)*a+(a<=b)*b.
std::string lmax(const std::string& a, const std::string& b) {
  return fmt::format("(({0})>({1}))*({0})+(({0})<=({1}))*({1})", a, b);
}
std::string lmin(const std::string& a, const std::string& b) {
  return fmt::format("(({0})<({1}))*({0})+(({0})>=({1}))*({1})", a, b);
}
std::string num(double v) { return fmt::format("{:.17g}", v); }

// The keys LAMMPS cannot honour (docs/lammps.md, "What the export refuses").
void check_exportable(const core::Scene& s) {
  auto refuse = [&](const char* key, const std::string& dflt, const std::string& why) {
    std::string value = s.value_text(key);
    if (value.empty()) value = dflt + " (default)";
    throw core::InputError(s.source, s.line_of(key), key, value, why);
  };
  if (s.protocol.relaxer != core::Relaxer::damped)
    refuse("protocol.relaxer", "\"fire\"",
           "LAMMPS has no FIRE minimizer for granular pair styles with tangential history: set "
           "protocol.relaxer = \"damped\" (docs/lammps.md: what the export runs and what it changes)");
}

// The largest divisor of max_relax_steps among 50, 25, 20, 10, 5, 4, 2, 1: the interval of
// the convergence check, so that every relaxation ends on a checked step.
long check_interval(long max_steps) {
  for (long c : {50L, 25L, 20L, 10L, 5L, 4L, 2L})
    if (max_steps % c == 0 && max_steps >= 10 * c) return c;
  return 1;
}

// init.data: the packing jamkit's engine starts from (engine::GenerateStart: the random
// placement, or start.from), positions, radii and box with 17 digits (read back they are the
// engine's doubles), velocities and spins when the start has them. Tangential springs cannot be
// written (a data file has no pair history): LAMMPS starts them at zero (docs/lammps.md).
std::string data_file(const core::Packing& p, const core::Scene& s) {
  std::string out;
  out.reserve(80 * p.size() + 400);
  const std::string what =
      s.start.from.empty()
          ? fmt::format("the random placement of {} (system.seed = {})", s.source, s.system.seed)
          : fmt::format("the start of {} (start.from = {}{})", s.source, s.start.from,
                        s.start.state >= 0 ? fmt::format(", start.state = {}", s.start.state) : std::string());
  out += fmt::format("LAMMPS data file written by jamkit export lammps (jamkit {}): {}\n\n", kVersion, what);
  out += fmt::format("{} atoms\n1 atom types\n\n", p.size());
  out += fmt::format("0 {} xlo xhi\n0 {} ylo yhi\n-0.5 0.5 zlo zhi\n\n", num(p.box.lx), num(p.box.ly));
  // atom_style sphere: id type diameter density x y z. The density is reset by the script
  // (set density/disc 1/pi: m = r^2, docs/run-file.md, Units).
  out += "Atoms # sphere\n\n";
  for (std::size_t k = 0; k < p.size(); ++k)
    out += fmt::format("{} 1 {} 0.318309886183791 {} {} 0\n", k + 1, num(2.0 * p.radius[k]), num(p.x[k]), num(p.y[k]));
  const bool v = p.vx.size() == p.size() && p.vy.size() == p.size();
  const bool w = p.friction > 0.0 && p.omega.size() == p.size();  // the engine ignores spins without friction
  if (v || w) {
    // atom_style sphere: id vx vy vz wx wy wz; the engine starts with the same (docs/engine.md).
    out += "\nVelocities\n\n";
    for (std::size_t k = 0; k < p.size(); ++k)
      out += fmt::format("{} {} {} 0 0 0 {}\n", k + 1, v ? num(p.vx[k]) : "0", v ? num(p.vy[k]) : "0",
                         w ? num(p.omega[k]) : "0");
  }
  return out;
}

struct ScriptParams {
  double dt = 0.0;
  double phi0 = 0.0;
  double phi_cap = 0.0;
  double box_min = 0.0;
  long chunk = 1;
  std::int64_t last_k = 0;
  std::size_t n = 0;
};

std::string input_script(const core::Scene& s, const ScriptParams& q) {
  const auto& c = s.contact;
  const auto& pr = s.protocol;
  const bool hertz = c.law == core::ContactLaw::hertz;
  const double drag = engine::RelaxOptions{}.drag;  // the damped relaxer's background drag per unit mass
  const double ziso = c.friction > 0.0 ? 3.0 : 4.0;
  std::string o;
  auto L = [&](const std::string& line) { o += line, o += '\n'; };
  L(fmt::format("# in.jamkit: the protocol of jamkit scene {} for LAMMPS (written by jamkit {} export lammps).", s.source, kVersion));
  L("# Run in this directory:  mpirun -np K lmp -in in.jamkit      then: jamkit import lammps . -o run.h5");
  L("# What it does and where it differs from jamkit's engine: jamkit's docs/lammps.md,");
  L("# \"Running a jamkit scene on LAMMPS\". Every number below comes from the scene; do not edit.");
  L("");
  L("# ---- the scene ----");
  L(fmt::format("variable first    equal {}   # protocol.first_mean_overlap", num(pr.first_mean_overlap)));
  L(fmt::format("variable spd      equal {}   # protocol.states_per_decade", pr.states_per_decade));
  L(fmt::format("variable lastk    equal {}   # grid index of the last state (first at or beyond the target)", q.last_k));
  L(fmt::format("variable win      equal {}   # 10^(1/(4 spd)): a state lands within a quarter grid spacing", num(std::pow(10.0, 0.25 / pr.states_per_decade))));
  L(fmt::format("variable firstmax equal {}   # protocol.first_state_max_overlap", num(pr.first_state_max_overlap)));
  L(fmt::format("variable tol      equal {}   # protocol.tol (forces)", num(pr.tol)));
  L(fmt::format("variable toltq    equal {}   # 0.95 protocol.tol (torques: estimated, docs/lammps.md)", num(0.95 * pr.tol)));
  L(fmt::format("variable maxrelax equal {}   # protocol.max_relax_steps", pr.max_relax_steps));
  L(fmt::format("variable maxstates equal {}  # protocol.max_states", pr.max_states));
  L(fmt::format("variable phicap   equal {}   # jamkit's phi cap (docs/engine.md, Limits)", num(q.phi_cap)));
  L(fmt::format("variable boxmin   equal {}   # narrowest box side: 2 (2 r_max + skin)", num(q.box_min)));
  L(fmt::format("variable xiunj1   equal {}   # unjammed below (mean overlap; jamkit: largest overlap)", num(1e-3 * pr.first_mean_overlap)));
  L(fmt::format("variable xiunj2   equal {}   # unjammed below this mean overlap when z < zunj", num(1e-1 * pr.first_mean_overlap)));
  L(fmt::format("variable zunj     equal {}", num(0.8 * ziso)));
  L("variable coarsemax equal 0.02   # jamkit's coarse step in phi while unjammed");
  L("");
  L("units           lj");
  L("dimension       2");
  L("atom_style      sphere");
  L("boundary        p p p");
  L("newton          on");
  L("comm_modify     vel yes");
  L("atom_modify     sort 0 0.0");
  L("read_data       init.data");
  L("set             group all density/disc 0.318309886183791   # m = r^2");
  L("neighbor        0.3 bin");
  L("neigh_modify    delay 0 every 1 check yes");
  // gran/hooke/history Kn Kt gamma_n gamma_t xmu dampflag: dashpots per unit effective mass
  // (docs/engine.md, Contact laws); gran/hertz/history scales all four by sqrt(xi R_eff).
  L(fmt::format("pair_style      gran/{}/history {} {} {} {} {} 1", hertz ? "hertz" : "hooke", num(c.kn),
                num(c.kn * c.kt_over_kn), num(c.damping_normal), num(c.damping_tangential), num(c.friction)));
  L("pair_coeff      * *");
  L("fix             integrate all nve/sphere disc                # I = m r^2 / 2");
  L("fix             twod all enforce2d");
  L("fix             fpair all store/force                        # the contact forces, before the drag");
  // The damped relaxer's drag (docs/engine.md, Relaxation): -drag m v and -drag I omega. fix
  // langevin at T = 0 (no noise) with `omega yes` applies -(m/damp) v and -(4/3)(m r^2/damp)
  // omega (measured, docs/lammps.md); damp = 4/3 / (drag/2) gives the rotational part exactly,
  // and fix addforce the rest of the translational one.
  const double damp = (4.0 / 3.0) / (0.5 * drag);
  L(fmt::format("fix             drag all langevin 0.0 0.0 {} 1 omega yes   # T = 0: drag {} I omega, {} m v", num(damp),
                num(drag), num(1.0 / damp)));
  L(fmt::format("variable        dragx atom -{}*mass*vx", num(drag - 1.0 / damp)));
  L(fmt::format("variable        dragy atom -{}*mass*vy", num(drag - 1.0 / damp)));
  L(fmt::format("fix             dragt all addforce v_dragx v_dragy 0.0     # the rest of the drag {} m v", num(drag)));
  L(fmt::format("timestep        {}", num(q.dt)));
  L("");
  L("# ---- what a relaxation measures (docs/engine.md, Relaxation) ----");
  L("compute         rad all property/atom radius");
  L("compute         rot all property/atom omegaz tqz");
  L("compute         ca all contact/atom");
  L("variable        rz atom c_rad*c_ca");
  L("variable        area atom PI*c_rad*c_rad");
  L("compute         sums all reduce sum c_ca v_rz v_area");
  L("compute         pp all property/local patom1 patom2 cutoff radius");
  L("compute         pd all pair/local dist force fx fy p1 p2 p4 cutoff radius");
  L("compute         pdsum all reduce sum c_pd[1] c_pd[2]");
  L("variable        fres atom sqrt(f_fpair[1]*f_fpair[1]+f_fpair[2]*f_fpair[2])");
  L(fmt::format("variable        tqres atom abs(c_rot[2]+{}*mass*c_rad*c_rad*c_rot[1])/c_rad   # the torque without the drag",
                num(0.5 * drag)));
  L("compute         maxes all reduce max v_fres v_tqres");
  L("variable        nc equal 0.5*c_sums[1]");
  L("variable        phi equal c_sums[3]/(lx*ly)");
  L("variable        z equal c_sums[1]/atoms");
  L("variable        fnmean equal c_pdsum[2]/(v_nc+(v_nc<0.5))");
  L("variable        ximean equal (c_sums[2]-c_pdsum[1])/(v_nc+(v_nc<0.5))   # sum_i r_i z_i - sum |d_ij|");
  L("variable        res equal c_maxes[1]/(v_fnmean+1e-300)");
  L("variable        tres equal c_maxes[2]/(v_fnmean+1e-300)");
  L("variable        unjam equal (v_nc<0.5)||(v_ximean<v_xiunj1)||((v_ximean<v_xiunj2)&&(v_z<v_zunj))");
  L("variable        bal equal (v_fnmean>0)&&(v_res<=v_tol)&&(v_tres<=v_toltq)");
  L("variable        conv equal v_unjam||v_bal");
  L(fmt::format("fix             halt all halt {} v_conv > 0.5 error continue message no", q.chunk));
  // Progress in log.lammps: a relaxation's residuals every 10 checks, and at its first and last
  // step (a long job that is stopped still says how far its last relaxation got).
  L(fmt::format("thermo          {}   # the residuals and <xi_n> every 10 convergence checks", 10 * q.chunk));
  L("thermo_style    custom step v_res v_tres v_ximean v_z");
  L("thermo_modify   norm no flush yes");
  L("");
  L("# ---- the protocol (docs/engine.md, Protocol; differences: docs/lammps.md) ----");
  L("variable        k equal 0           # next grid index");
  L("variable        nstored equal 0");
  L("variable        jammed equal 0");
  L("variable        slope equal 0       # secant d<xi_n>/dphi; <= 0: unknown");
  L("variable        coarse equal ${coarsemax}");
  L("variable        dphi equal ${coarsemax}");
  L(fmt::format("variable        phic equal {}", num(q.phi0)));
  L("variable        xic equal 0");
  L("variable        since equal 0       # relaxations since the last stored state");
  L("variable        stuck equal 0       # relaxations in a row at max_relax_steps");
  L("variable        nrelax equal 0");
  L("variable        totsteps equal 0");
  L("print           \"# one line per stored state, written after its dumps are closed\" file states.txt screen no");
  L("");
  L("# ---- relax the start (docs/engine.md, Protocol 1: jamkit's relax_start) ----");
  L("# Unjammed: compress in coarse steps. Jammed (a jammed start.from): continue the grid from its");
  L("# <xi_n>, skipping the grid values whose window lies below it, and aim at the next one.");
  L("variable        s0 equal $(step)");
  L("run             ${maxrelax}");
  L("variable        steps equal $(step-v_s0)");
  L("variable        nrelax equal 1");
  L("variable        totsteps equal ${steps}");
  L("variable        phic equal $(v_phi)");
  L("if \"$(v_unjam) > 0.5\" then \"jump SELF compress\"");
  L("variable        jammed equal 1");
  L("variable        xic equal $(v_ximean)");
  L("label           skipgrid");
  L("  if \"${k} < ${lastk} && $(v_first*10^(v_k/v_spd)*v_win) < ${xic}\" then \"variable k equal $(v_k+1)\" \"jump SELF skipgrid\"");
  L("variable        g equal $(v_first*10^(v_k/v_spd))");
  L(fmt::format("variable        dphi equal $({})", lmax("(v_g-v_xic)/0.5", "1e-14*v_phic")));
  L("");
  L("label           compress");
  L("  if \"${nstored} >= ${maxstates}\" then \"variable reason string max_states\" \"jump SELF finish\"");
  L("  if \"${stuck} >= 3 || ${since} >= 2000\" then \"variable reason string no_progress\" \"jump SELF finish\"");
  L("  variable      phit equal $(v_phic+v_dphi)");
  L("  if \"${phit} > ${phicap}\" then \"variable reason string phi_cap\" \"jump SELF finish\"");
  L("  variable      shrink equal $(sqrt(v_phic/v_phit))");
  L(fmt::format("  if \"$({}) < ${{boxmin}}\" then \"variable reason string box_too_small\" \"jump SELF finish\"",
                lmin("lx*v_shrink", "ly*v_shrink")));
  L("  change_box    all x scale ${shrink} y scale ${shrink} remap");
  L("  velocity      all set 0.0 0.0 0.0");
  L("  set           group all omega 0.0 0.0 0.0");
  L("  variable      s0 equal $(step)");
  L("  run           ${maxrelax}");
  L("  variable      steps equal $(step-v_s0)");
  L("  variable      xi equal $(v_ximean)");
  L("  variable      un equal $(v_unjam)");
  L("  variable      cv equal $(v_conv)");
  L("  variable      rs equal $(v_res)");
  L("  variable      trs equal $(v_tres)");
  L("  variable      fnm equal $(v_fnmean)");
  L("  variable      phin equal $(v_phi)");
  L("  variable      ncn equal $(v_nc)");
  L("  variable      nrelax equal $(v_nrelax+1)");
  L("  variable      since equal $(v_since+1)");
  L("  variable      totsteps equal $(v_totsteps+v_steps)");
  L("  variable      stuck equal $((v_cv<0.5)*(v_stuck+1))");
  L("  variable      phic equal ${phin}");
  L("  if \"${un} > 0.5\" then \"jump SELF unjammed\"");
  L("  variable      g equal $(v_first*10^(v_k/v_spd))");
  L("  variable      ns equal $((v_jammed>0.5)*(v_xi-v_xic)/v_dphi+(v_jammed<0.5)*v_xi/v_dphi)");
  L("  variable      slope equal $((v_ns>0)*v_ns+(v_ns<=0)*v_slope)");
  L("  variable      jammed equal 1");
  L("  variable      xic equal ${xi}");
  L("  variable      af equal $((v_nstored<0.5)&&(v_firstmax>0)&&(v_cv>0.5)&&(v_xi>=v_g/v_win)&&(v_xi<=v_firstmax))");
  L("  if \"${af} > 0.5\" then \"jump SELF acceptfirst\"");
  L("  if \"${xi} > $(v_g*v_win)\" then \"jump SELF overshoot\"");
  L("  if \"${xi} >= $(v_g/v_win)\" then \"jump SELF store\"");
  L("  # jammed below the window: aim at the grid value along the secant");
  L(fmt::format("  variable      dphi equal $({})", lmax("(v_g-v_xi)/(v_slope+0.5*(v_slope<=0))", "1e-14*v_phic")));
  L("  jump          SELF compress");
  L("");
  L("label           overshoot");
  L("  # beyond the window: unload along the secant (jamkit undoes the step instead)");
  L(fmt::format("  variable      dphi equal $({})", lmax("(v_g-v_xi)/(v_slope+0.5*(v_slope<=0))", "-v_coarsemax")));
  L(fmt::format("  variable      coarse equal $({})", lmax(lmin("0.5*v_coarse", "-v_dphi"), "v_coarse/16")));
  L("  jump          SELF compress");
  L("");
  L("label           unjammed");
  L(fmt::format("  variable      coarse equal $({})", lmin("1.25*v_coarse", "v_coarsemax")));
  L("  variable      jammed equal 0");
  L("  variable      slope equal 0");
  L("  variable      dphi equal ${coarse}");
  L("  jump          SELF compress");
  L("");
  L("label           acceptfirst");
  L("  # the first jammed state up to first_state_max_overlap is stored where it lands; the grid continues above it");
  L("  label         advance");
  L("  if \"${k} < ${lastk} && $(v_first*10^((v_k+1)/v_spd)) <= $(v_xi*v_win)\" then \"variable k equal $(v_k+1)\" \"jump SELF advance\"");
  L("label           store");
  L("  variable      term string converged");
  L("  if \"${cv} < 0.5\" then \"variable term string max_steps\"");
  L("  dump          da all custom 1 state-${nstored}.atoms id type x y radius");
  L("  dump_modify   da sort id format float %.17g");
  L("  dump          dc all local 1 state-${nstored}.contacts c_pp[1] c_pp[2] c_pd[1] c_pd[2] c_pd[3] c_pd[4] c_pd[5] c_pd[6] c_pd[7]");
  L("  dump_modify   dc format float %.17g");
  L("  run           0 post no");
  L("  undump        da");
  L("  undump        dc");
  L("  print         \"state ${nstored} grid ${k} xi $(v_xi:%.17g) phi $(v_phin:%.17g) res $(v_rs:%.6g) tres $(v_trs:%.6g) fn $(v_fnm:%.17g) contacts ${ncn} steps ${steps} total_steps ${totsteps} relaxations ${nrelax} termination ${term}\" append states.txt screen no");
  L("  print         \"jamkit-state ${nstored} stored\"");
  L("  variable      nstored equal $(v_nstored+1)");
  L("  variable      since equal 0");
  L("  if \"${k} >= ${lastk}\" then \"variable reason string target_reached\" \"jump SELF finish\"");
  L("  variable      k equal $(v_k+1)");
  L("  variable      g equal $(v_first*10^(v_k/v_spd))");
  L(fmt::format("  variable      dphi equal $({})", lmax("(v_g-v_xi)/(v_slope+0.5*(v_slope<=0))", "1e-14*v_phic")));
  L("  jump          SELF compress");
  L("");
  L("label           finish");
  L("print           \"end ${reason} states ${nstored} relaxations ${nrelax} steps ${totsteps}\" file end.txt");
  L("print           \"jamkit-end ${reason}\"");
  return o;
}

std::string readme(const core::Scene& s, std::size_t n) {
  return fmt::format(
      "This directory runs jamkit scene {} (N = {}) on LAMMPS.\n\n"
      "  in.jamkit   the protocol as a LAMMPS input (LAMMPS 29Sep2021 or later, GRANULAR package)\n"
      "  init.data   the packing jamkit's engine starts from: {}\n"
      "  scene.toml  the scene, verbatim (read back by jamkit import)\n\n"
      "Run it here, on K MPI ranks (as root add --allow-run-as-root):\n\n"
      "  cd {}\n"
      "  mpirun -np K lmp -in in.jamkit\n\n"
      "LAMMPS writes log.lammps, states.txt (one line per stored state), state-<k>.atoms and\n"
      "state-<k>.contacts (the dumps of each stored state) and end.txt (why it stopped). Then:\n\n"
      "  jamkit import lammps {} -o run.h5\n"
      "  jamkit analyze run.h5 --all --json analysis.json\n\n"
      "What the script does, and where it differs from jamkit's own engine (damped dynamics\n"
      "instead of FIRE, overshoots unloaded instead of undone): jamkit's docs/lammps.md,\n"
      "\"Running a jamkit scene on LAMMPS\"; sizes and routes: docs/scale.md.\n",
      s.source, n,
      s.start.from.empty() ? fmt::format("the random placement for system.seed = {}", s.system.seed)
                           : fmt::format("start.from = {} (tangential springs start at zero)", s.start.from),
      ".", ".");
}

}  // namespace

Runner add_export(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("export", "Write a scene's protocol for another engine (lammps)");
  struct Opts {
    std::string engine, scene, output;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("engine", o->engine, "Target engine: lammps")->required()->check(CLI::IsMember({"lammps"}));
  cmd->add_option("scene", o->scene, "Scene file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output, "Directory to write (must not exist, or be empty)")->required();
  return [o, &g] {
    const core::Scene scene = core::load_scene(o->scene);
    check_exportable(scene);

    const fs::path dir(o->output);
    std::error_code ec;
    const auto st = fs::symlink_status(dir, ec);
    if (fs::exists(st)) {
      if (!fs::is_directory(st))
        throw core::InputError(o->output, 0, "-o", o->output, "exists and is not a directory");
      if (!fs::is_empty(dir, ec))
        throw core::InputError(o->output, 0, "-o", o->output,
                               "is not empty: export writes a fresh directory (a LAMMPS run's files would mix)");
    }
    const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec))
      throw core::InputError(o->output, 0, "-o", parent.string(), "the parent directory does not exist");

    // What jamkit's engine starts from: the random placement, or start.from read and checked as
    // generate does (docs/engine.md, Limits: dt, tol floor, box, memory of the placement), before
    // anything is written.
    const core::Packing p = engine::GenerateStart::from_scene(scene).packing;
    std::size_t springs = 0;
    if (scene.contact.friction > 0.0)
      for (const auto& c : p.contacts) springs += c.ft != 0.0;
    ScriptParams q;
    q.n = p.size();
    double min_mass = 1e300, max_r = 0.0, min_r = 1e300;
    for (double r : p.radius) min_mass = std::min(min_mass, r * r), max_r = std::max(max_r, r), min_r = std::min(min_r, r);
    q.dt = scene.protocol.dt > 0.0 ? scene.protocol.dt : engine::automatic_dt(scene, min_mass, max_r);
    q.phi0 = p.packing_fraction();
    q.phi_cap = engine::max_packing_fraction(scene, min_r);
    q.box_min = engine::min_box_side(max_r);
    q.chunk = check_interval(scene.protocol.max_relax_steps);
    q.last_k = engine::expected_states(scene) - 1;

    // Everything into a temporary sibling, renamed into place: DIR is complete or absent.
    const fs::path tmp = parent / fmt::format(".{}.partial-{}-{:08x}", dir.filename().string(), ::getpid(),
                                              std::random_device{}());
    try {
      fs::create_directory(tmp);
      auto put = [&](const char* name, const std::string& text) {
        std::ofstream f(tmp / name, std::ios::binary);
        f << text;
        f.flush();
        if (!f) throw core::InputError((dir / name).string(), 0, "-o", o->output, "cannot be written (disk full?)");
      };
      put("in.jamkit", input_script(scene, q));
      put("init.data", data_file(p, scene));
      put("scene.toml", scene.text);
      put("README", readme(scene, q.n));
      if (fs::exists(dir, ec)) fs::remove(dir);  // the empty directory checked above
      fs::rename(tmp, dir);
    } catch (const fs::filesystem_error& e) {
      fs::remove_all(tmp, ec);
      throw core::InputError(o->output, 0, "-o", o->output, fmt::format("cannot be written: {}", e.code().message()));
    } catch (...) {
      fs::remove_all(tmp, ec);
      throw;
    }
    if (g.verbosity() != apps::Verbosity::quiet) {
      if (springs > 0)
        fmt::print(stderr,
                   "export: note: the start ({}) has {} contacts with a tangential force: LAMMPS starts every "
                   "tangential spring at zero (a data file has no pair history), jamkit's engine keeps them "
                   "(docs/lammps.md)\n",
                   scene.start.from, springs);
      if (scene.contact.law == core::ContactLaw::hertz && scene.contact.friction > 0.0)
        fmt::print(stderr,
                   "export: note: contact.law = \"hertz\": LAMMPS gran/hertz/history's tangential force is "
                   "kt sqrt(xi R) times the whole tangential displacement, jamkit's builds it incrementally "
                   "(docs/lammps.md)\n");
      fmt::print("export: {} disks, {} grid states, dt {:.6g}, gran/{}/history, damped dynamics -> {} "
                 "(run: cd {} && mpirun -np K lmp -in in.jamkit)\n",
                 q.n, q.last_k + 1, q.dt, scene.contact.law == core::ContactLaw::hertz ? "hertz" : "hooke",
                 o->output, o->output);
    }
    return 0;
  };
}

}  // namespace jamkit::apps
