"""experiments/priors_report.py on hand-made numbers: the screen lists kldetached once it was screened on MT50,
a complete confirmation renders its verdicts from the numbers, an incomplete one none. Run: python3 -m unittest discover -s
experiments/tests (numpy only)."""

import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import priors_report as pr  # noqa: E402

TASKS = [f"task-{i}" for i in range(10)]


def ev(rate, bench_seed, seed):
    """An evaluation whose tasks succeed on a `rate` share of 20 start states each (drawn per policy seed)."""
    rng = np.random.default_rng(seed)
    tasks = {t: {"episodes": [{"success": bool(s)} for s in rng.random(20) < rate]} for t in TASKS}
    mean = float(np.mean([e["success"] for t in tasks.values() for e in t["episodes"]]))
    return {"mean_success_rate": mean, "benchmark_seed": bench_seed, "tasks": tasks}


def raw_for(confirm_rates, screen):
    raw = {"evals": {}, "offline": {}, "field": {}, "priors": {}, "metrics": {}, "jobs": []}
    for i, (arm, rate) in enumerate(screen.items()):
        name = "fm_s0" if arm == "fm" else f"lafm_{arm}_s0"
        raw["evals"][name] = ev(rate, pr.SCREEN_SEED, 100 + i)
    for j, (run, rate) in enumerate(confirm_rates.items()):
        for s in pr.driver.PRIOR_CONFIRM_SEEDS:
            name = f"{run}_s{s}"
            raw["evals"][name] = ev(rate, pr.CONFIRM_SEED, 1000 * j + s)
            lafm = run != "fm"
            raw["offline"][name] = {"action_l1": 0.17, "transport_cost": 20.0 if lafm else 30.0}
            raw["field"][name] = {"flow_loss": [], "observation_sensitivity": [], "action_l1": [], "ce_accuracy_train": 0.7,
                                  "ce_accuracy_heldout": 0.6, "code_swap": {"sensitivity": 0.06} if lafm else None}
            raw["metrics"][name] = {"sigma_ratio_median": 1.0} if lafm else {}
    return raw


class PriorsReport(unittest.TestCase):
    SCREEN = {"fm": 0.78, "moments": 0.81, "floor": 0.79, "codesample": 0.77, "kldetached": 0.79, "paper": 0.78}

    def render(self, raw, screen=None):
        """The page of `raw`, with the screen's pick (moments) from `screen` instead of files."""
        screen = screen or {a: self.SCREEN[a] for a in ("moments", "floor", "codesample", "kldetached")}
        old = pr.driver.priors_screen
        pr.driver.priors_screen = lambda *dirs: (tuple(screen), screen)
        try:
            return pr.render(raw)
        finally:
            pr.driver.priors_screen = old

    def test_the_screen_lists_kldetached_once_it_was_screened_on_mt50(self):
        md = self.render(raw_for({"lafm_moments": 0.85, "lafm_paper": 0.75, "fm": 0.80}, self.SCREEN))
        self.assertIn("| kldetached |", md)

    def test_a_clear_win_is_called_a_win_and_changes_the_default(self):
        md = self.render(raw_for({"lafm_moments": 0.90, "lafm_paper": 0.60, "fm": 0.70}, self.SCREEN))
        self.assertIn("**The confirmed arm is `moments`.**", md)
        self.assertIn("**Target (not beaten by FM while staying LAFM): met**", md)
        self.assertIn("the confirmed arm (it beats the paper arm)", md)
        self.assertNotIn("no verdict yet", md)

    def test_a_clear_loss_is_reported_as_a_loss_and_keeps_the_paper_default(self):
        md = self.render(raw_for({"lafm_moments": 0.60, "lafm_paper": 0.90, "fm": 0.90}, self.SCREEN))
        self.assertIn("**Target (not beaten by FM while staying LAFM): not met**", md)
        self.assertIn("the paper settings stay", md)

    def test_the_verdict_waits_for_every_evaluation_and_diagnostic(self):
        drops = (("evals", "lafm_moments_s14"), ("evals", "fm_s12"), ("evals", "lafm_paper_s14"),
                 ("field", "lafm_moments_s11"), ("offline", "fm_s10"))
        for kind, name in drops:
            raw = raw_for({"lafm_moments": 0.85, "lafm_paper": 0.75, "fm": 0.80}, self.SCREEN)
            del raw[kind][name]
            md = self.render(raw, {"moments": 0.81, "floor": 0.79, "codesample": 0.77})
            self.assertIn("no verdict yet", md, name)
            self.assertNotIn("The confirmed arm is", md, name)


if __name__ == "__main__":
    unittest.main()
