"""experiments/mm_report.py on hand-made numbers: NMI's known values, the steering table's counts, the mode
tables skip what is missing; the RTC page's paired test, switch jumps and target. Run: .venv-sim/bin/python -m unittest discover -s experiments/tests (.ci/setup-sim.sh)."""

import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import mm_report  # noqa: E402


def ev(hist):
    return {"mean_success_rate": 0.5, "tasks": {"reach-v3": {"success_rate": 0.5, "strategies": {"histogram": hist}}}}


class MmReport(unittest.TestCase):
    def test_nmi_known_values(self):
        self.assertAlmostEqual(mm_report.nmi([0, 0, 1, 1], [5, 5, 7, 7]), 1.0)  # the same partition, renamed
        self.assertAlmostEqual(mm_report.nmi([0, 1, 0, 1], [0, 0, 1, 1]), 0.0)  # independent
        self.assertEqual(mm_report.nmi([0, 0, 0], [1, 2, 3]), 0.0)  # a constant carries nothing
        # a is a function of b: I = H(a) = ln 2, H(b) = 1.5 ln 2, NMI = ln 2 / (2.5 ln 2 / 2) = 0.8.
        self.assertAlmostEqual(mm_report.nmi([0, 0, 1, 1], [0, 0, 1, 2]), 0.8, places=6)

    def test_steering_counts_the_first_decision_and_every_decision(self):
        raw = {"evals": {"mt10mm/lafm_style_s0_code0": ev({"left": 8, "right": 1, "none": 1}),
                         "mt10mm/lafm_style_s1_code0": ev({"left/left": 6, "left/above": 2, "above/above": 2}),
                         "mt10mm/lafm_style_s0_code2": ev({"above": 10}),
                         "mt10mm/lafm_moments_s0_k10": ev({"right": 10})}}
        t = mm_report.steering(raw, "lafm_style")
        self.assertEqual(set(t), {"left", "above"})  # code 1 was not evaluated: no row
        self.assertEqual(t["left"]["episodes"], 20)
        self.assertEqual(t["left"]["fractions"], {"left": 0.8, "right": 0.05, "above": 0.1, "none": 0.05})
        self.assertEqual(t["left"]["every_decision"], 0.7)  # 8 single-decision + 6 left/left of 20
        self.assertEqual(t["above"]["fractions"]["above"], 1.0)
        self.assertIsNone(t["left"]["nearest"])  # no per-episode records
        raw["evals"]["mt10mm/lafm_style_s0_code2"]["tasks"]["reach-v3"]["episodes"] = [
            {"strategy": "above/left"}, {"strategy": "above"}, {"strategy": "left"}, {"strategy": "right"}]
        self.assertEqual(mm_report.steering(raw, "lafm_style")["above"]["nearest"], {"left": 0.25, "right": 0.25, "above": 0.5})

    def test_target_needs_both_tests_at_one_step_count(self):
        self.assertEqual(mm_report.target_lines({}), [])
        line = mm_report.target_lines({1: [True, False], 2: [False, False], 4: [False, True], 10: [False, False]})[1]
        self.assertIn("not met at any step count tested (the interaction alone at 1; Wall-MM alone at 4).", line)
        line = mm_report.target_lines({1: [True, True], 10: [False, None]})[1]
        self.assertIn("met at 1 Euler step(s); pending at 2, 4, 10 step(s).", line)

    def test_amendment_rule_needs_every_code_nearest_in_more_than_half(self):
        eps = lambda names: [{"strategy": n} for n in names]
        raw = {"evals": {}}
        for k, own in enumerate(("left", "right", "above")):
            e = ev({"none": 4})
            e["tasks"]["reach-v3"]["episodes"] = eps([own, own, own, "left" if own != "left" else "right"])
            for seed in range(3):
                raw["evals"][f"mt10mm/fm_lac_style_label_s{seed}_code{k}"] = e
        L = mm_report.steering_lines("fm_lac_style_label", mm_report.steering(raw, "fm_lac_style_label"))
        self.assertIn("- By the amendment's rule (more than half for every k), the code steers `fm_lac_style_label`.", L)
        self.assertIn("| right | 12 | 0.00 | 0.00 | 0.00 | 1.00 | 0.00 |", L)  # every episode beyond the calibrated distance
        del raw["evals"]["mt10mm/fm_lac_style_label_s2_code0"]
        L = mm_report.steering_lines("fm_lac_style_label", mm_report.steering(raw, "fm_lac_style_label"))
        self.assertTrue(any("steers `fm_lac_style_label` (not every code and seed evaluated yet)" in x for x in L))
        raw["evals"]["mt10mm/fm_lac_style_label_s2_code0"] = raw["evals"]["mt10mm/fm_lac_style_label_s0_code0"]
        for seed in range(3):  # code 2: nearest to "above" in 2 of 4 episodes, not more than half
            raw["evals"][f"mt10mm/fm_lac_style_label_s{seed}_code2"] = {"mean_success_rate": 0.2 * seed, "tasks": {"reach-v3": {
                "strategies": {"histogram": {"none": 4}}, "episodes": eps(["above", "above", "left", "right"])}}}
        L = mm_report.steering_lines("fm_lac_style_label", mm_report.steering(raw, "fm_lac_style_label"))
        self.assertIn("- By the amendment's rule (more than half for every k), the code does not steer `fm_lac_style_label`.", L)
        self.assertIn("- Success while commanded (mean over seeds): left 0.500, right 0.500, above 0.200.", L)
        del raw["evals"]["mt10mm/fm_lac_style_label_s0_code1"]
        L = mm_report.steering_lines("fm_lac_style_label", mm_report.steering(raw, "fm_lac_style_label"))
        self.assertTrue(any("not every code and seed evaluated yet" in x for x in L))
        self.assertFalse(any("amendment's rule (more" in x for x in mm_report.steering_lines("lafm_style", mm_report.steering(raw, "fm_lac_style_label"))))

    def test_mode_table_averages_over_seeds_and_marks_what_is_missing(self):
        modes = lambda tv: [{"kind": 0, "tv_distance": tv, "averaging": 0.2, "averaging_demos": 0.05}]
        e = ev({"left": 10})
        e["tasks"]["reach-v3"]["strategies"] |= {"follows_no_strategy": 0.1, "mean_switches": 0.5, "threshold": 0.02}
        # Successful episodes' distances 0.01, 0.03, 0.05 m: median ratio 1.5; the failure's is left out.
        e["tasks"]["reach-v3"]["episodes"] = [{"success": True, "strategy_distance": d} for d in (0.01, 0.03, 0.05)] + [
            {"success": False, "strategy_distance": 0.5}]
        raw = {"evals": {"mt10mm/fm_s0_k1": e}, "rtc": {},
               "offline": {"mt10mm/fm_s0_k1": {"modes": modes(0.1)}, "mt10mm/fm_s1_k1": {"modes": modes(0.3)}}}
        rows = [r for r in mm_report.mode_tables(raw) if r.startswith("| mt10mm")]
        self.assertEqual(rows, ["| mt10mm | fm | 1 | 0.20 ± 0.14 | 0.20 ± 0.00 [0.05] | – | – | 0.10 | 0.50 | 1.50 |"])

    def test_per_task_table_lists_every_step_count(self):
        e = lambda rate, none: {"mean_success_rate": rate, "tasks": {"reach-v3": {"success_rate": rate, "strategies": {"follows_no_strategy": none}}}}
        raw = {"evals": {"wallmm/fm_s0_k1": e(0.2, 0.5), "wallmm/fm_s1_k1": e(0.4, 0.7), "wallmm/fm_s0_k10": e(0.9, 0.1)}}
        L = mm_report.per_task_table(raw)
        self.assertIn("| reach-v3 | 0.30 / – / – / 0.90 |", L)  # seeds averaged; 2 and 4 steps not in
        self.assertIn("| reach-v3 | 0.60 / – / – / 0.10 |", L)
        self.assertIn("### Per task, wallmm: rollouts following no strategy at 1 / 2 / 4 / 10 Euler steps (mean over seeds)", L)

    def test_interaction_and_its_two_differences(self):
        cell = lambda row: {"mean_success_rate": float(np.mean(row)), "tasks": {
            "reach-v3": {"success_rate": float(np.mean(row)), "episodes": [{"success": bool(x), "rand_vec": [v]} for v, x in enumerate(row)]}}}
        half = [1, 0] * 10
        rates = {("mt10mm", "lafm_moments"): [1] * 20, ("mt10mm", "fm"): half, ("det", "lafm_moments"): half, ("det", "fm"): half}
        evals = {f"{study}/{key}_s{s}_k10": cell(row) for (study, key), row in rates.items()
                 for s in (range(3) if study == "mt10mm" else range(10, 13))}
        md = mm_report.render_mm({"evals": evals, "offline": {}, "rtc": {}, "nmi": {}, "steering": {}})
        self.assertIn("- Interaction at 10 step(s): +50.0 points", md)
        self.assertIn("  - MT10-MM: LAFM beats FM: +50.0 points", md)
        self.assertIn("  - deterministic demos: LAFM is within noise of FM: +0.0 points", md)
        self.assertNotIn("rollouts following no strategy", md)  # no evaluation had --strategies

    def test_field_table_skips_runs_without_codes(self):
        f = lambda acc, sep: {"ce_accuracy_heldout": acc, "code_swap": {"sensitivity": 0.01, "output_change": 0.02},
                              "prior_separation": {"median": sep} if sep is not None else None}
        raw = {"field": {"mt10mm/fm_s0": {"code_swap": None}, "mt10mm/lafm_style_s0": f(0.4, 0.05), "mt10mm/lafm_style_s1": f(0.6, 0.15),
                         "mt10mm/fm_lac_s0": f(0.7, None)}}
        L = mm_report.field_table(raw)
        self.assertIn("| mt10mm | lafm_style | 2 | 0.50 ± 0.14 | 0.010 ± 0.000 | 0.020 ± 0.000 | 0.100 ± 0.071 |", L)
        self.assertIn("| mt10mm | fm_lac | 1 | 0.70 | 0.010 | 0.020 | – |", L)
        self.assertFalse(any(r.startswith("| mt10mm | fm |") for r in L))
        self.assertEqual(mm_report.field_table({"field": {}}), [])

    def test_tables_without_results_are_empty(self):
        raw = {"evals": {}, "offline": {}, "rtc": {}}
        self.assertEqual(mm_report.mode_tables(raw), [])
        self.assertEqual(mm_report.per_task_table(raw), [])
        self.assertIn("0 evaluations in.", mm_report.render_mm(raw | {"nmi": {}, "steering": {}}))


def rtc_eval(success, switch, within=0.05, tasks=("reach-v3", "push-v3")):
    """One RTC cell's evaluation: `success` [T][V] 0/1 per task and start state; the same smoothness in every task."""
    sm = {"switch_delta": switch, "switch_steps": 10, "within_delta": within, "within_steps": 40}
    return {"mean_success_rate": float(np.mean(success)), "tasks": {
        t: {"episodes": [{"success": bool(x), "rand_vec": [i, v]} for v, x in enumerate(row)], "smoothness": sm,
            "success_rate": float(np.mean(row)), "mean_length": 100.0}
        for i, (t, row) in enumerate(zip(tasks, success))}}


class RtcReport(unittest.TestCase):
    def test_paired_same_resamples_policies_jointly(self):
        a = [np.array([[1.0, 0.0, 1.0, 0.0]]) for _ in range(3)]
        t = mm_report.paired_same(a, a)
        self.assertEqual((t["diff"], t["lo"], t["hi"], t["p"]), (0.0, 0.0, 0.0, 1.0))  # a cell against itself: exactly 0
        # The policies differ a lot, but each gains exactly 0.25 everywhere: a joint draw sees no spread, while
        # resampling the two cells' policies separately (metaworld_report's test of different policies) does.
        base = [np.full((1, 4), x) for x in (0.0, 0.5, 0.5)]
        up = [b + 0.25 for b in base]
        t = mm_report.paired_same(up, base)
        self.assertAlmostEqual(t["lo"], 0.25)
        self.assertAlmostEqual(t["hi"], 0.25)
        self.assertLess(mm_report.mr.paired_bootstrap(up, base)["lo"], 0.0)

    def test_render_computes_the_verdicts_and_the_target(self):
        good, half = [[1, 1, 1, 1], [1, 1, 1, 1]], [[1, 0, 1, 0], [1, 1, 0, 0]]
        rtc = {}
        for k in mm_report.RTC_KEYS:
            for s in range(3):
                cells = {"sync": rtc_eval(good, 0.1), "naive_d2": rtc_eval(half, 0.4), "rtc_d2": rtc_eval(good, 0.1),
                         "naive_d4": rtc_eval(half, 0.5), "rtc_d4": rtc_eval(good, 0.3)}
                rtc |= {f"mt10mm/{k}_s{s}_{c}": e for c, e in cells.items()}
        md = mm_report.render_rtc({"rtc": rtc})
        self.assertIn("30 of 48 evaluations in.", md)
        self.assertIn("| fm | 1.000 ± 0.000 (3) | 0.500 ± 0.000 (3) | 1.000 ± 0.000 (3) |", md)
        self.assertIn("- D = 2: rtc_d2 beats naive_d2: +50.0 points", md)
        self.assertIn("Switch jump of rtc_d2 over naive_d2's: 0.25 pooled (per policy 0.25-0.25)", md)
        self.assertIn("Switch jump of rtc_d4 over naive_d4's: 0.60 pooled", md)
        self.assertIn("rtc_d2 vs sync: rtc_d2 is within noise of sync: +0.0 points", md)
        self.assertIn("- D = 4, S = 6: not enough policies in both cells yet.", md)
        self.assertIn("Target (at every D ≥ 2", md)
        self.assertIn("not all cells are in yet", md)
        self.assertIn("D = 4: beats naive, within noise of or above sync, jump more than half", md)
        self.assertIn("| push-v3 | 1.00 | 0.50 | 1.00 | 0.50 | 1.00 | +0.0 / +0.0 |", md)

    def test_figures_need_results_and_the_switch_figure_needs_traces(self):
        with tempfile.TemporaryDirectory() as d:
            self.assertIsNone(mm_report.rtc_figures({"rtc": {}}, d))
            rtc = {f"mt10mm/fm_s0_{c}": rtc_eval([[1, 0], [0, 1]], 0.1) for c in ("sync", "naive_d4", "rtc_d4")}
            self.assertEqual(mm_report.rtc_figures({"rtc": rtc}, d), {"folder": d, "switch_task": None})
            self.assertEqual(os.listdir(d), ["success.png"])
            for c in ("naive_d4", "rtc_d4"):
                rtc[f"mt10mm/fm_s0_{c}"]["tasks"]["reach-v3"]["episodes"][0]["trace"] = {
                    "actions": [[0.1 * (i >= 5), 0, 0, 0] for i in range(12)], "switch": [int(i in (0, 5, 10)) for i in range(12)]}
            drawn = mm_report.rtc_figures({"rtc": rtc}, d)
            self.assertEqual(sorted(os.listdir(d)), ["success.png", "switch.png"])
            self.assertEqual(drawn["switch_task"], "reach-v3")
            md = mm_report.render_rtc({"rtc": rtc}, drawn)
            self.assertIn("episode 0 of the first task (reach-v3)", md)
            self.assertIn("(rtc_metaworld_figures/success.png)", md)
            self.assertIn("(rtc_metaworld_figures/switch.png)", md)

    def test_per_task_table_averages_policies_and_lengths(self):
        rtc = {}
        for s in range(2):
            for c, ok in (("sync", 1), ("naive_d2", 1), ("rtc_d2", s), ("naive_d4", 0), ("rtc_d4", 0)):
                e = rtc_eval([[ok, ok], [1, 1]], 0.1)
                for r in e["tasks"].values():
                    r["mean_length"] += 10 * s * c.startswith("rtc")
                rtc[f"mt10mm/fm_s{s}_{c}"] = e
        L = mm_report.rtc_per_task({"rtc": rtc})
        self.assertIn("| reach-v3 | 1.00 | 1.00 | 0.50 | 0.00 | 0.00 | +5.0 / +5.0 |", L)
        self.assertIn("| push-v3 | 1.00 | 1.00 | 1.00 | 1.00 | 1.00 | +5.0 / +5.0 |", L)

    def test_different_start_states_are_refused(self):
        rtc = {f"mt10mm/fm_s{s}_{c}": rtc_eval([[1, 0], [0, 1]], 0.1) for s in range(3) for c in ("rtc_d2", "naive_d2")}
        rtc["mt10mm/fm_s1_naive_d2"]["tasks"]["reach-v3"]["episodes"][0]["rand_vec"] = [9, 9]
        with self.assertRaisesRegex(ValueError, "fm seed 1: cells rtc_d2 and naive_d2 were evaluated from different start states"):
            mm_report.rtc_test({"rtc": rtc}, "rtc_d2", "naive_d2")


if __name__ == "__main__":
    unittest.main()
