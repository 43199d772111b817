#!/usr/bin/python3
"""A failed or at-bound fit is drawn hollow and kept out of the autoscaled range (fig2 of
jamkit_report.py, and the study report's figures through the same helpers).

usage: check_failed_fits.py REPORT_SCRIPT_DIR OUT_DIR   (exit 0 when every check holds)
"""
import os
import sys

sys.path.insert(0, sys.argv[1])
import jamkit_report as jr  # noqa: E402


def state(k, xi, delta, err, at_bound=(), converged=True):
    return {"state": k, "mean_overlap": xi,
            "fit_fn": {"nu": 0.5, "b": 0.2, "w": 1.0, "delta": delta, "N": 1.0, "converged": converged,
                       "at_bound": list(at_bound),
                       "errors": {"nu": 0.01, "b": 0.01, "w": 0.01, "delta": err, "N": 0.01}}}


def main():
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    # The default report's failure: state 0's fit ends with b at its bound, delta = 5.1 +- 36.8.
    states = [state(0, 1e-5, 5.1, 36.8, at_bound=["b"]), state(1, 2e-5, 1.70, 0.05), state(2, 4e-5, 1.75, 0.04),
              state(3, 8e-5, 1.80, 0.05), state(4, 1.6e-4, 9.0, 1.0, converged=False)]
    rec = jr.Recorder()
    assert jr.fig2(rec, out, ["png"], [("run", states)])
    d = rec.data["fig2_fit_parameters"]["delta"]
    lo, hi = d["axis"]["ylim"]
    # The range holds the good fits with their error bars, and neither failed value nor its bar.
    assert lo <= 1.70 - 0.05 and hi >= 1.80 + 0.05, (lo, hi)
    assert hi < 2.5 and lo > 1.0, (lo, hi)
    assert d["run"]["state"] == [1, 2, 3], d["run"]["state"]
    assert d["run"]["failed_state"] == [0, 4], d["run"]["failed_state"]
    assert d["run"]["failed_value"] == [5.1, 9.0]
    # The hollow markers are drawn (clamped into the range) and the legend says what they are.
    fig_axes = rec.data["fig2_fit_parameters"]
    assert set(fig_axes) >= {"delta", "b", "w", "nu"}
    assert os.path.exists(os.path.join(out, "fig2_fit_parameters.png"))
    # ok_range on its own: the margin and the log form.
    lo, hi = jr.ok_range([1.0, 2.0], [0.0, 0.5])
    assert abs(lo - (1.0 - 0.12)) < 1e-12 and abs(hi - (2.5 + 0.12)) < 1e-12, (lo, hi)
    lo, hi = jr.ok_range([1e-3, 1e-2], [2e-3, 0.0], log=True)
    assert abs(lo - 1e-3 / 1.3) < 1e-15 and abs(hi - 1e-2 * 1.3) < 1e-15, (lo, hi)
    print("check_failed_fits: ok")


if __name__ == "__main__":
    main()
