"""experiments/mm_report.py on hand-made numbers: NMI's known values, the steering table's counts, the mode
tables skip what is missing. Run: python3 -m unittest discover -s experiments/tests (numpy only)."""

import os
import sys
import unittest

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
        t = mm_report.steering(raw)
        self.assertEqual(set(t), {"left", "above"})  # code 1 was not evaluated: no row
        self.assertEqual(t["left"]["episodes"], 20)
        self.assertEqual(t["left"]["fractions"], {"left": 0.8, "right": 0.05, "above": 0.1, "none": 0.05})
        self.assertEqual(t["left"]["every_decision"], 0.7)  # 8 single-decision + 6 left/left of 20
        self.assertEqual(t["above"]["fractions"]["above"], 1.0)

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

    def test_tables_without_results_are_empty(self):
        raw = {"evals": {}, "offline": {}, "rtc": {}}
        self.assertEqual(mm_report.mode_tables(raw), [])
        self.assertEqual(mm_report.per_task_table(raw), [])
        self.assertIn("0 evaluations in.", mm_report.render_mm(raw | {"nmi": {}, "steering": {}}))


if __name__ == "__main__":
    unittest.main()
