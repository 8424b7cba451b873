"""experiments/metaworld_report.py on hand-made results: the verdict follows the numbers, missing
runs and missing values are reported as missing (never a crash), unpaired start states are refused.
Run: python3 -m unittest discover -s experiments/tests (numpy only)."""

import contextlib
import io
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import metaworld_report as report  # noqa: E402

TASKS = ["reach-v3", "push-v3"]


def evaluation(successes, benchmark_seed=1000):
    """An eval JSON with `successes[task] = [0/1 per start state]`."""
    tasks = {}
    for t, s in zip(TASKS, successes):
        eps = [{"success": bool(x), "length": 10, "variation": i, "rand_vec": [i, 0.5, 0.0, 0.1, 0.8, 0.0]} for i, x in enumerate(s)]
        tasks[t] = {"success_rate": sum(s) / len(s), "mean_length": 10.0, "episodes": eps}
    return {"tasks": tasks, "mean_success_rate": sum(sum(s) / len(s) for s in successes) / len(successes), "benchmark_seed": benchmark_seed}


def offline(l1, hit=None, miss=None, acc=None):
    return {"action_l1": l1, "transport_cost": 40.0, "transport_cost_gaussian": 70.0, "ce_accuracy": acc,
            "action_l1_code_hit": hit, "action_l1_code_miss": miss}


def raw(lafm, fm, **extra):
    r = {"plan": "mt10", "evals": {"lafm": {str(i): evaluation(s) for i, s in enumerate(lafm)},
                                   "fm": {str(i): evaluation(s) for i, s in enumerate(fm)}},
         "offline": {"lafm": {"0": offline(0.1, 0.09, None, 0.6)}, "fm": {"0": offline(0.11)}}, "priors": {}, "lam": {}, "arms": []}
    r.update(extra)
    return r


class Report(unittest.TestCase):
    def test_identical_results_are_within_noise(self):
        s = [[[1, 0, 1, 0] * 5, [1, 1, 0, 0] * 5]] * 3
        t = report.paired_bootstrap([report.successes(e, TASKS)[k] for e in [raw(s, s)["evals"]["lafm"]] for k in e],
                                    [report.successes(e, TASKS)[k] for e in [raw(s, s)["evals"]["fm"]] for k in e], iterations=500)
        self.assertEqual(t["diff"], 0.0)
        self.assertLessEqual(t["lo"], 0.0)
        self.assertGreaterEqual(t["hi"], 0.0)
        self.assertIn("within noise", report.verdict(t))

    def test_one_seed_gets_no_verdict(self):
        # A clear difference, but one seed on a side: the seed variation is unseen, so no verdict.
        one = [report.successes({"0": evaluation([[1] * 20, [1] * 20])}, TASKS)["0"]]
        three = [report.successes({"0": evaluation([[0] * 20, [0] * 20])}, TASKS)["0"]] * 3
        t = report.paired_bootstrap(one, three, iterations=200)
        self.assertGreater(t["lo"], 0.0)
        self.assertIn("no verdict", report.verdict(t, "ACT"))
        self.assertIn("ACT beats FM", report.verdict(report.paired_bootstrap(one * 3, three, iterations=200), "ACT"))

    def test_interval_covers_a_seed_effect(self):
        # Seeds that disagree widen the interval beyond what the start states alone give.
        seeds = [[[1] * 20, [1] * 20], [[0] * 20, [0] * 20], [[1] * 20, [0] * 20]]
        lafm = [report.successes({"0": evaluation(s)}, TASKS)["0"] for s in seeds]
        fm = [report.successes({"0": evaluation([[1, 0] * 10, [0, 1] * 10])}, TASKS)["0"]] * 3
        t = report.paired_bootstrap(lafm, fm, iterations=2000)
        self.assertAlmostEqual(t["diff"], 0.0)
        self.assertGreater(t["hi"] - t["lo"], 0.3)

    def test_verdict_follows_the_numbers(self):
        good, bad = [[[1] * 20, [1] * 20]] * 3, [[[0] * 20, [1, 0] * 10]] * 3
        md = report.render(raw(good, bad))
        self.assertIn("**LAFM beats FM.**", md)
        md = report.render(raw(bad, good))
        self.assertIn("**LAFM loses to FM.**", md)

    def test_missing_values_and_runs_say_missing(self):
        s = [[[1, 0] * 10, [0, 1] * 10]] * 2
        r = raw(s, s)
        r["arms"] = [{"name": "chunk", "methods": ["lafm"], "note": "chunk priors"}]
        r["evals"]["lafm_chunk"] = {"0": evaluation([[1] * 20, [0] * 20])}
        r["offline"]["lafm_chunk"] = {"0": offline(None)}
        md = report.render(r)  # action_l1_code_miss is None everywhere, fm_lac and the confirmation are absent
        self.assertIn("missing", md)
        self.assertNotIn("fm_lac", md.split("## Offline")[0])
        ab, rows = report.ablation(r)
        self.assertIn("| chunk | lafm | chunk priors | 0.500 |", ab)
        self.assertEqual(rows["confirm_pick"], ["paper"])  # chunk's delta is 0: nothing but the paper arm
        r["arms"].append({"name": "sigma1", "methods": ["lafm", "fm_lac"], "note": "sigma 1"})
        ab, rows = report.ablation(r)
        self.assertIn("| sigma1 | lafm | sigma 1 | missing | missing |", ab)
        self.assertIn("| sigma1 | fm_lac | sigma 1 | missing | missing |", ab)
        self.assertIsNone(rows["confirm_pick"])
        self.assertIn("Not yet decided: the LAFM screen runs of sigma1 are missing.", ab)
        del r["evals"]["fm"]
        md = report.render(r)
        self.assertIn("- lafm vs fm: missing.", md)

    def test_the_reading_says_where_the_screens_reference_seed_lies(self):
        r = raw([[[1, 0] * 10, [0, 1] * 10]] * 2, [[[1, 0] * 10, [0, 1] * 10]] * 2)
        r["evals"]["lafm"]["1"] = evaluation([[1] * 20, [1] * 20])  # seed 0 (0.5) is the lowest of lafm's seeds
        r["arms"] = [{"name": "chunk", "methods": ["lafm"], "note": "chunk priors"}]
        r["evals"]["lafm_chunk"] = {"0": evaluation([[1] * 20, [1] * 20])}
        ab, _ = report.ablation(r)
        self.assertIn("lafm's seed 0, the screen's reference, is the lowest of its 2 main seeds, so its arms' Δs lean positive", ab)
        self.assertIn("above the range of their method's main seeds: none; below it: none", ab)
        r["evals"]["lafm_chunk"] = {"0": evaluation([[0] * 20, [0] * 20])}
        ab, _ = report.ablation(r)
        self.assertIn("below it: chunk (lafm)", ab)

    def test_spearman_sees_a_monotone_relation_and_not_noise(self):
        rho, p = report.spearman([1, 2, 3, 4, 5, 6, 7, 8], [0.1, 0.3, 0.2, 0.5, 0.6, 0.8, 0.7, 0.9])
        self.assertGreater(rho, 0.9)
        self.assertLess(p, 0.01)
        rho, p = report.spearman([1, 2, 3, 4, 5, 6, 7, 8], [0.5, 0.1, 0.9, 0.3, 0.3, 0.8, 0.2, 0.6])
        self.assertGreater(p, 0.05)
        self.assertEqual(report.spearman([1, 2, 3, 4, 5], [0.5] * 5), (None, None))  # no spread: no correlation

    def test_confirmation_pick_follows_the_screen(self):
        import metaworld_run as driver

        self.assertEqual(driver.confirm_pick({"paper": -0.05, "a": 0.02, "b": 0.04, "c": 0.01, "d": -0.01}), ["paper", "b", "a"])
        self.assertEqual(driver.confirm_pick({"paper": 0.1, "a": 0.0, "b": -0.02}), ["paper"])
        # 435/500 episodes both: a float difference in the last bit is no ranking
        self.assertEqual(driver.confirm_pick({"paper": 0.0, "a": 0.8699999999999999 - 0.824, "b": 0.87 - 0.824, "c": 0.01}), ["paper", "a", "b"])
        self.assertEqual(driver.confirm_pick({"paper": 0.0, "b": 0.87 - 0.824, "a": 0.8699999999999999 - 0.824}), ["paper", "b", "a"])

    def test_mt50_groups_claim_only_on_large_groups(self):
        s = [[[1, 0] * 10, [0, 1] * 10]] * 2
        r = raw(s, s, plan="mt50", groups={"big": TASKS * 4, "small": ["push-v3"]})
        md = report.render(r)
        self.assertIn("| small | 1 |", md)
        self.assertIn("description only", md.split("| small |")[1].split("\n")[0])

    def test_mt50_main_table_is_the_chosen_arms_runs(self):
        good, bad = [[[1] * 20, [1, 0] * 10]] * 5, [[[0, 1] * 10, [0] * 20]] * 5
        r = raw(bad, bad, plan="mt50", chosen="steps3x", main_keys={"lafm": "lafm_steps3x", "fm": "fm_steps3x", "fm_lac": "fm_lac",
                                                                     "act": "act", "lafm_paper": "lafm_paper"},
                steps={f"{k}_s{i}": 22273 for k in ("lafm_steps3x", "fm_steps3x") for i in range(5)})
        r["evals"]["lafm_steps3x"] = {str(i): evaluation(s) for i, s in enumerate(good)}
        r["evals"]["fm_steps3x"] = {str(i): evaluation(s) for i, s in enumerate(bad)}
        md = report.render(r)
        self.assertIn("| task | lafm | fm |", md)  # the plain-named runs are not the main table
        self.assertIn("| **mean** | **0.750 ± 0.000** | **0.250 ± 0.000** |", md)
        self.assertIn("22273 training steps", md)
        self.assertIn("LAFM beats FM", md)
        self.assertIn("target, LAFM at least 3 points above FM and significant: reached", md)
        self.assertNotIn("Smoke test", md)
        del r["evals"]["fm_steps3x"]["4"]
        md = report.render(r)
        self.assertIn("**Smoke test**", md)
        self.assertIn("significant: not decided: a smoke test", md)

    def test_mt50_carries_the_mt10_explanation_computed_from_the_numbers(self):
        lafm, fm = [[[0, 1] * 10, [0] * 20]] * 3, [[[1] * 20, [1, 0] * 10]] * 3
        assoc = [{"metric": "action_l1", "label": "offline action L1", "runs": 20, "rho": -0.7, "p": 0.0004},
                 {"metric": "trace_sigma", "label": "trace Σ_k", "runs": 20, "rho": 0.1, "p": 0.6}]
        conf = {"arm": "steps3x", "vs_fm": {"diff": -0.016, "lo": -0.039, "hi": 0.012, "p": 0.24, "seeds_a": 5, "seeds_b": 5}}
        r = raw(lafm, fm, plan="mt50", chosen="steps3x", mt10_ablation={"confirmation": conf, "associations": assoc})
        r["offline"] = {"lafm": {str(i): offline(0.25 + i / 100) for i in range(3)}, "fm": {str(i): offline(0.17 + i / 100) for i in range(3)}}
        r["priors"] = {"lafm": {str(i): {"trace_sigma": 0.01} for i in range(3)}}
        md = report.render(r).split("## What the MT10 ablation says about it")[1].split("## Reading")[0]
        self.assertIn("LAFM is within noise of FM (-1.6 points", md)
        self.assertIn("offline action L1 went with success (Spearman ρ = -0.70", md)
        self.assertIn("every LAFM seed above every FM seed", md)
        self.assertIn("LAFM's is the worse of the two, which agrees with the test above", md)
        self.assertIn("no association of success with trace Σ_k", md)
        # LAFM's L1 lower than FM's while it loses: the association does not explain the loss.
        r["offline"]["lafm"], r["offline"]["fm"] = r["offline"]["fm"], r["offline"]["lafm"]
        md = report.render(r).split("## What the MT10 ablation says about it")[1]
        self.assertIn("every LAFM seed below every FM seed", md)
        self.assertIn("the better of the two, which does not explain the test above", md)
        # No significant metric on MT10: nothing to carry over but that.
        r["mt10_ablation"]["associations"] = [a | {"p": 0.5} for a in assoc]
        self.assertIn("MT10 offers no explanation", report.render(r))

    def test_act_gets_a_column_when_its_evals_exist(self):
        s = [[[1, 0] * 10, [0, 1] * 10]] * 3
        r = raw(s, s)
        self.assertNotIn("act", report.render(r).split("## Success rate per task")[1].split("\n")[2])
        r["evals"]["act"] = {str(i): evaluation([[1] * 20, [1, 0] * 10]) for i in range(3)}
        r["offline"]["act"] = {"0": {"method": "act", "samples": 10, "action_l1": 0.2}}  # what eval-offline writes for ACT
        md = report.render(r)
        self.assertIn("| task | lafm | fm | act |", md)
        self.assertIn("- ACT − FM: ", md)
        self.assertIn("| act | 0.2000 | missing | missing |", md)

    def test_compute_line_names_the_jobs_that_ran_with_two_threads(self):
        r = raw([[[1, 0] * 10, [0, 1] * 10]], [[[1, 0] * 10, [0, 1] * 10]])
        r["jobs"] = [{"job": "train fm_s0", "start": 0, "end": 3600, "rc": 0},
                     {"job": "train act_s0", "start": 0, "end": 1800, "rc": 0, "threads": 2},
                     {"job": "train act_s1", "start": 0, "end": 36, "rc": 130, "threads": 2},  # finished later at 1 thread
                     {"job": "train act_s1", "start": 36, "end": 1800, "rc": 0, "threads": 1}]
        self.assertIn("2.0 process-hours, 1.0 h from the first to the last (two 1-thread processes at a time, "
                      "except 1 job finished with 2 threads (train act_s0),", report.render(r))
        r["jobs"][1]["threads"] = 1
        self.assertIn("(two 1-thread processes at a time, paused", report.render(r))

    def test_the_archived_lam_summary_outlives_a_relabelling(self):
        was, same = {"histogram": [2, 2], "nmi_task": 1.0}, {"histogram": [2, 2], "nmi_task": 0.9}
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            self.assertIs(report.kept_lam("runs/labelled", {"histogram": [3, 1], "nmi_task": 0.5}, was), was)
        self.assertIn("runs/labelled: code histogram [3, 1] differs from the archive's [2, 2]", err.getvalue())
        self.assertIs(report.kept_lam("runs/labelled", same, was), same)  # the same labels: recomputed
        self.assertIs(report.kept_lam("runs/labelled", None, was), was)  # the datasets are gone
        self.assertIs(report.kept_lam("runs/labelled", same, None), same)
        self.assertIsNone(report.kept_lam("runs/labelled", None, None))

    def test_unpaired_start_states_are_refused(self):
        s = [[[1, 0] * 10, [0, 1] * 10]]
        r = raw(s, s)
        r["evals"]["fm"]["0"]["tasks"]["push-v3"]["episodes"][3]["rand_vec"] = [9, 9, 9, 9, 9, 9]
        with self.assertRaises(SystemExit):
            report.render(r)


if __name__ == "__main__":
    unittest.main()
