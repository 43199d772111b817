// jamkit report on fixture runs (tests/python/make_report_fixture.py): every plotted array is
// compared with the analysis it was drawn from (tests/python/check_report.py), the VTK files
// with the run (tests/python/check_vtk.py); missing data gives a report saying so.
#include <catch2/catch.hpp>

#include <filesystem>

#include "helpers.hpp"

using namespace jamkit;

namespace {

const std::string kPython = JAMKIT_PYTHON;
const std::string kPy = std::string(JAMKIT_SOURCE_DIR) + "/tests/python/";

std::string make_fixture(const test::TempDir& dir, const std::string& mode) {
  const std::string out = dir.file("fx_" + mode);
  const auto r = test::run_command(kPython + " " + kPy + "make_report_fixture.py " + out + " " + mode);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

std::string analysis_args(const std::string& fx) {
  return fx + "/run.h5 --analysis " + fx + "/analysis.json --hist " + fx + "/analysis.h5";
}

void check_report(const std::string& rep, const std::string& fx, const std::string& mode,
                  const std::string& extra = "") {
  const auto r = test::run_command(kPython + " " + kPy + "check_report.py " + rep + " " + fx + " " +
                                   mode + " " + extra);
  INFO(r.output);
  CHECK(r.exit_code == 0);
}

}  // namespace

TEST_CASE("report draws the analysis of a run and writes its VTK series", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "full");
  const std::string other = make_fixture(dir, "frictionless");
  const std::string rep = dir.file("report");
  const auto r = test::run_jamkit("report " + analysis_args(fx) + " -o " + rep + " --vtk --compare " +
                                  other + "/analysis.json --labels this other");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("6 of 9 figures"));
  CHECK_THAT(r.output, Catch::Contains("states.pvd (4 states"));
  check_report(rep, fx, "full", other + "/analysis.json");
  for (const char* f : {"report.md", "summary.csv", "summary.json", "analysis.json", "analysis.h5",
                        "fig6_force_chains.pdf", "fig2_fit_parameters.pdf"})
    CHECK(std::filesystem::exists(rep + "/" + f));
  const auto v = test::run_command(kPython + " " + kPy + "check_vtk.py " + rep + "/vtk " + fx + "/run.h5 0.5");
  INFO(v.output);
  CHECK(v.exit_code == 0);
  CHECK_THAT(test::read_text(rep + "/report.md"), Catch::Contains("vtk/states.pvd"));
}

TEST_CASE("report --vtk --clusters labels disks and contacts with the rigid clusters", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "full");
  const std::string rep = dir.file("report");
  const auto r = test::run_jamkit("report " + fx + "/run.h5 -o " + rep + " --vtk --clusters --no-figures");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The labels against jamkit rigidity --clusters --json of each state.
  const auto v = test::run_command(kPython + " " + kPy + "check_vtk_clusters.py " + rep + "/vtk " + fx +
                                   "/run.h5 " + JAMKIT_BINARY + " 4");
  INFO(v.output);
  CHECK(v.exit_code == 0);
  CHECK_THAT(v.output, Catch::Contains("vtk cluster labels ok: 4 states"));
  // Without --clusters: no label arrays.
  const auto r2 = test::run_jamkit("report " + fx + "/run.h5 -o " + dir.file("plain") + " --vtk --no-figures");
  REQUIRE(r2.exit_code == 0);
  CHECK_THAT(test::read_text(dir.file("plain") + "/vtk/state_0_disks.vtp"), !Catch::Contains("in_largest"));
  CHECK_THAT(test::read_text(rep + "/vtk/state_0_disks.vtp"), Catch::Contains("in_largest"));
}

TEST_CASE("report draws the states it is asked for", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "full");
  const auto r = test::run_jamkit("report " + analysis_args(fx) + " -o " + dir.file("rep") +
                                  " --formats png --states 3 1 --state 0");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  check_report(dir.file("rep"), fx, "full", "--chosen 3,1 --single 0");
  const std::string md = test::read_text(dir.file("rep/report.md"));
  CHECK_THAT(md, Catch::Contains("Distributions drawn for states 3, 1; single-state panels use state 0."));
}

TEST_CASE("report of a run with one state", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "one_state");
  const auto r = test::run_jamkit("report " + analysis_args(fx) + " -o " + dir.file("rep") + " --formats png");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("only one jammed state"));
  check_report(dir.file("rep"), fx, "one_state");
}

TEST_CASE("report of a run without a jammed state says what is missing", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "unjammed");
  const auto r = test::run_jamkit("report " + analysis_args(fx) + " -o " + dir.file("rep") +
                                  " --formats png --vtk");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("1 of 9 figures"));
  CHECK_THAT(r.output, Catch::Contains("time = state index"));
  check_report(dir.file("rep"), fx, "unjammed");
  const auto v = test::run_command(kPython + " " + kPy + "check_vtk.py " + dir.file("rep/vtk") + " " +
                                   fx + "/run.h5 0.5");
  INFO(v.output);
  CHECK(v.exit_code == 0);
}

TEST_CASE("report of a frictionless run has no tangential figures", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "frictionless");
  const auto r = test::run_jamkit("report " + analysis_args(fx) + " -o " + dir.file("rep") +
                                  " --formats png --vtk");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("frictionless"));
  check_report(dir.file("rep"), fx, "frictionless");
  const auto v = test::run_command(kPython + " " + kPy + "check_vtk.py " + dir.file("rep/vtk") + " " +
                                   fx + "/run.h5 0");
  INFO(v.output);
  CHECK(v.exit_code == 0);
}

TEST_CASE("report rejects bad input with exit code 2 and one line", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "one_state");
  auto r = test::run_jamkit("report /no/such/run.h5 -o " + dir.file("a") + " --analysis " + fx + "/analysis.json");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("/no/such/run.h5"));
  r = test::run_jamkit("report " + fx + "/run.h5 -o " + dir.file("b") + " --analysis /no/such.json");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("/no/such.json"));
  test::write_text(dir.file("bad.json"), "{\"states\": [ {\"state\": 0,");
  r = test::run_jamkit("report " + fx + "/run.h5 -o " + dir.file("c") + " --analysis " + dir.file("bad.json") +
                       " --hist " + fx + "/analysis.h5");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("not JSON"));
  // --analysis without --hist: the run file must hold the histograms (analyze writes none by default).
  r = test::run_jamkit("report " + fx + "/run.h5 -o " + dir.file("c2") + " --analysis " + fx + "/analysis.json");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--hist"));
  r = test::run_jamkit("report " + analysis_args(fx) + " -o " + dir.file("d") + " --state 7");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--state 7"));
  r = test::run_jamkit("report " + fx + "/run.h5 -o " + dir.file("e") + " --hist " + fx + "/analysis.h5");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("without --analysis"));
}

TEST_CASE("installed jamkit finds the installed plotting script", "[cli]") {
  test::TempDir dir;
  const std::string prefix = dir.file("prefix");
  auto r = test::run_command("cmake --install " + std::string(JAMKIT_BUILD_DIR) + " --prefix " + prefix);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(std::filesystem::exists(prefix + "/share/jamkit/jamkit_report.py"));
  const std::string fx = make_fixture(dir, "one_state");
  r = test::run_command(prefix + "/bin/jamkit -v report " + analysis_args(fx) + " -o " +
                        dir.file("rep") + " --formats png");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains(prefix + "/share/jamkit/jamkit_report.py"));
  CHECK(std::filesystem::exists(dir.file("rep/report.md")));
}

TEST_CASE("report --rigidity draws the distance from isostaticity from each state's rank", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "full");
  const std::string rep = dir.file("report");
  const auto r = test::run_jamkit("report " + fx + "/run.h5 -o " + rep + " --rigidity --formats png");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(std::filesystem::exists(rep + "/fig7_isostaticity.png"));
  CHECK_THAT(r.output, Catch::Contains("8 of 9 figures"));  // fig8 needs --clusters; fig9 (scaling) is drawn
  // What fig. 7 plots is the analysis's rank-based indeterminacy per non-rattler, and that is
  // 2 Nc - rank for every state (and rank <= 3 N').
  const auto a = test::run_command(kPython + " -c \"import json,math; "
      "A={s['state']: s for s in json.load(open('" + rep + "/analysis.json'))['states']}; "
      "D=json.load(open('" + rep + "/figure_data.json')); assert D['drawn']['fig7_isostaticity']; "
      "f=D['figures']['fig7_isostaticity']['indeterminacy']['frictional']; assert len(f['state'])>=2, f; "
      "g=[A[k]['rigidity'] for k in f['state']]; "
      "assert all(x['indeterminacy']==x['unknowns']-x['rank'] and x['rank']<=x['equations'] for x in g); "
      "assert all(abs(p-x['indeterminacy']/x['n_nonrattlers'])<1e-12 for p,x in zip(f['per_disk'],g)); "
      "S=json.load(open('" + rep + "/summary.json')); assert 'indeterminacy' in S['columns']\"");
  INFO(a.output);
  CHECK(a.exit_code == 0);
  // Without it the figure is not drawn and the report says how to get it; with --analysis it
  // is an input error.
  const std::string plain = dir.file("plain");
  REQUIRE(test::run_jamkit("report " + analysis_args(fx) + " -o " + plain + " --formats png").exit_code == 0);
  CHECK_THAT(test::read_text(plain + "/report.md"), Catch::Contains("jamkit analyze --all --rigidity"));
  CHECK_FALSE(std::filesystem::exists(plain + "/fig7_isostaticity.png"));
  const auto bad = test::run_jamkit("report " + analysis_args(fx) + " -o " + dir.file("bad") + " --rigidity");
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Catch::Contains("--rigidity"));
}

TEST_CASE("report runs the analysis in-process when no analysis is given", "[cli]") {
  test::TempDir dir;
  const std::string fx = make_fixture(dir, "full");
  const std::string rep = dir.file("report");
  const auto r = test::run_jamkit("report " + fx + "/run.h5 -o " + rep);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The analysis it wrote agrees with the fixture's independent numpy analysis (z, moments, R_f).
  const auto a = test::run_command(kPython + " -c \"import json,math,sys; "
      "A=json.load(open('" + rep + "/analysis.json'))['states']; "
      "B=json.load(open('" + fx + "/analysis.json'))['states']; "
      "assert len(A)==len(B); "
      "bad=[(k,s['state']) for s,t in zip(A,B) for k in ('z','z_iso','fn_sigma','rf_weak','triangles') "
      "if (s[k] is None)!=(t[k] is None) or (s[k] is not None and abs(s[k]-t[k])>1e-9*max(1,abs(t[k])))]; "
      "assert not bad, bad; "
      "assert all('fit_fn' in s for s in A)\"");
  INFO(a.output);
  CHECK(a.exit_code == 0);
  // The figures were drawn from that analysis: check them against it.
  const std::string view = dir.file("view");
  std::filesystem::create_directories(view);
  std::filesystem::create_symlink(rep + "/analysis.json", view + "/analysis.json");
  std::filesystem::create_symlink(rep + "/analysis.h5", view + "/analysis.h5");
  std::filesystem::create_symlink(fx + "/run.h5", view + "/run.h5");
  check_report(rep, view, "full");
}
