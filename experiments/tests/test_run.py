"""experiments/metaworld_run.py's resume logic: archived results restore a fresh clone, and a policy
whose every result is archived is not retrained, while one with a missing result is."""

import json
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import metaworld_run as driver  # noqa: E402


class Resume(unittest.TestCase):
    def plan(self, out):
        return driver.mt10_plan(out, [])

    def test_everything_to_do_on_an_empty_folder(self):
        with tempfile.TemporaryDirectory() as out:
            jobs = self.plan(out)
            self.assertEqual([j.name for j in driver.needed(jobs, set())], [j.name for j in jobs])

    def test_archived_results_skip_their_training_but_not_the_rest(self):
        with tempfile.TemporaryDirectory() as tmp:
            out, archive = f"{tmp}/out", f"{tmp}/archive"
            jobs = self.plan(out)
            by = {j.name: j for j in jobs}
            for name in ("eval fm_s1", "offline fm_s1", "eval lafm_s1"):
                (f,) = driver.archived(by[name])
                path = os.path.join(archive, os.path.relpath(f, out))
                os.makedirs(os.path.dirname(path), exist_ok=True)
                json.dump({}, open(path, "w"))
            for j in jobs:  # what run_plan does on a fresh clone
                for f in driver.archived(j):
                    driver.sync(archive, out, os.path.relpath(f, out))
            done = {j.name for j in jobs if os.path.exists(driver.done_path(j, out))}
            self.assertEqual(done, {"eval fm_s1", "offline fm_s1", "eval lafm_s1"})
            todo = {j.name for j in driver.needed(jobs, done)}
            self.assertNotIn("train fm_s1", todo)  # every result of it is archived
            self.assertIn("train lafm_s1", todo)  # its offline metrics and priors are not
            self.assertNotIn("eval lafm_s1", todo)
            self.assertIn("train lafm_s0", todo)  # the video job and the inference-only arm need it
            self.assertIn("demos", todo)


class Order(unittest.TestCase):
    def test_a_kept_checkpoint_at_its_planned_step_restores_the_run(self):
        with tempfile.TemporaryDirectory() as out:
            os.makedirs(f"{out}/mt10mm/demos/meta")  # the demos fix the training length
            json.dump({"total_frames": 1000}, open(f"{out}/mt10mm/demos/meta/info.json", "w"))
            jobs = driver.mm_plan(out, mt10_frames=1000)
            by = {j.name: j for j in jobs}
            train = by["mt10mm/train fm_s0"]
            for name, step in (("fm_s0", train.args["steps"]), ("fm_s1", train.args["steps"] - 1)):
                kept = by[f"mt10mm/keep {name}"].args["out"]
                for f in driver.KEPT:
                    os.makedirs(os.path.dirname(f"{kept}/{f}"), exist_ok=True)
                    with open(f"{kept}/{f}", "w") as fh:
                        fh.write(json.dumps({"step": step}) if f.endswith("state.json") else name)
            os.makedirs(by["mt10mm/train fm_s2"].args["out"])  # an interrupted training: left alone
            self.assertEqual(driver.restore_trained(jobs, out), ["mt10mm/train fm_s0"])
            self.assertTrue(os.path.exists(driver.done_path(train, out)))
            with open(f"{train.args['out']}/checkpoint/model.safetensors") as fh:
                self.assertEqual(fh.read(), "fm_s0")
            self.assertFalse(os.path.exists(by["mt10mm/train fm_s1"].args["out"]))  # its copy stopped short of the plan
            self.assertEqual(os.listdir(by["mt10mm/train fm_s2"].args["out"]), [])
            self.assertEqual(driver.restore_trained(jobs, out), [])  # once only
            # On a fresh clone nothing but the evaluations is needed, yet the labelled dataset they read is still made.
            todo = [j.name for j in jobs if j.kind in ("eval", "offline")]
            done = driver.settled(jobs, out, todo, ["mt10mm/train fm_s0"])
            self.assertIn("mt10mm/train fm_s0", done)
            for data in ("mt10mm/labelled", "mt10mm/lam"):  # (its demos exist here)
                self.assertNotIn(data, done)
            self.assertIn("mt10mm/labelled", driver.settled(jobs, out, todo))  # nothing restored: not needed, skipped

    def test_confirmation_runs_before_the_fm_arms_of_the_screen(self):
        names = [j.name for j in driver.mt10_plan("/tmp/x", ["paper"])]
        lafm_screen = max(i for i, n in enumerate(names) if n.startswith("eval lafm_") and n.endswith("_s0") and n != "eval lafm_s0")
        confirm = [i for i, n in enumerate(names) if n.endswith("_s10")]
        fm_screen = [i for i, n in enumerate(names) if n.startswith(("train fm_lac_", "train fm_")) and n.endswith("_s0")
                     and n not in ("train fm_s0", "train fm_lac_s0")]
        self.assertTrue(confirm and fm_screen)
        self.assertLess(lafm_screen, min(confirm))
        self.assertLess(max(confirm), min(fm_screen))

    def test_the_pick_waits_for_every_lafm_arm_and_reads_the_archive(self):
        smoke = driver.mt10_plan("/tmp/x", [], smoke=True, lafm_screen_only=True)
        self.assertLessEqual(max(j.args["steps"] for j in smoke if j.kind == "train"), 90)  # toy size in the first phase too
        first = [j.name for j in driver.mt10_plan("/tmp/x", [], lafm_screen_only=True)]
        self.assertFalse([n for n in first if n.startswith("train fm_lac_") and n.endswith("_s0") and n != "train fm_lac_s0"])
        with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as archive:
            os.makedirs(f"{out}/evals")
            os.makedirs(f"{archive}/evals")
            names = ["lafm_s0"] + [f"lafm_{a.name}_s0" for a in driver.ARMS if "lafm" in a.methods]
            for i, n in enumerate(names):
                json.dump({"mean_success_rate": 0.5 + 0.01 * i}, open(f"{(out, archive)[i % 2]}/evals/{n}.json", "w"))
            self.assertIsNone(driver.screen_deltas(out))
            deltas = driver.screen_deltas(out, archive)
            self.assertAlmostEqual(deltas[names[-1][len("lafm_"):-len("_s0")]], 0.01 * (len(names) - 1))


    def test_mt50_records_its_configuration_and_refuses_another(self):
        with tempfile.TemporaryDirectory() as archive:
            driver.record_chosen(archive, "steps3x", read_only=True)
            self.assertFalse(os.path.exists(f"{archive}/plan.json"))
            driver.record_chosen(archive, "steps3x", read_only=False)
            driver.record_chosen(archive, "steps3x", read_only=False)
            with open(f"{archive}/plan.json") as f:
                self.assertEqual(json.load(f), {"chosen": "steps3x"})
            with self.assertRaises(SystemExit):
                driver.record_chosen(archive, None, read_only=True)


if __name__ == "__main__":
    unittest.main()


class Priors(unittest.TestCase):
    def test_the_pick_confirms_moments_and_a_challenger_only_above_it(self):
        self.assertEqual(driver.priors_pick({"moments": 0.80, "floor": 0.79, "codesample": 0.78}), ["moments"])
        self.assertEqual(driver.priors_pick({"moments": 0.80, "floor": 0.82, "codesample": 0.81}), ["moments", "floor"])
        self.assertEqual(driver.priors_pick({"moments": 0.80, "floor": 0.80, "codesample": 0.80}), ["moments"])
        self.assertEqual(driver.priors_pick({"moments": 0.80, "floor": 0.81, "codesample": 0.79, "kldetached": 0.83}),
                         ["moments", "kldetached"])

    def test_kldetached_joins_the_mt50_screen_only_if_it_beat_moments_on_mt10(self):
        with tempfile.TemporaryDirectory() as out:
            os.makedirs(f"{out}/mt10/evals")
            os.makedirs(f"{out}/evals")
            self.assertEqual(driver.priors_screen(out), (None, None))
            for name, v in (("moments", 0.7), ("kldetached", 0.6)):
                json.dump({"mean_success_rate": v}, open(f"{out}/mt10/evals/lafm_{name}_s0.json", "w"))
            self.assertEqual(driver.priors_screen(out), (driver.PRIOR_SCREEN, None))
            json.dump({"mean_success_rate": 0.8}, open(f"{out}/mt10/evals/lafm_kldetached_s0.json", "w"))
            arms, _ = driver.priors_screen(out)
            self.assertIn("kldetached", arms)

    def test_the_confirmation_trains_new_seeds_on_the_reserved_benchmark_seed(self):
        with tempfile.TemporaryDirectory() as out:
            os.makedirs(f"{out}/demos/meta")
            json.dump({"total_frames": 37408}, open(f"{out}/demos/meta/info.json", "w"))
            jobs = driver.mt50_priors_plan(out, driver.PRIOR_SCREEN, ["moments"])
            evals = {j.name: j.args for j in jobs if j.kind == "eval" and not j.name.startswith("mt10/")}
            self.assertEqual(evals["eval lafm_moments_s10"]["benchmark_seed"], driver.CONFIRM_EVAL_SEED)
            self.assertEqual(evals["eval lafm_moments_s0"]["benchmark_seed"], driver.EVAL_SEED)
            self.assertIn("eval fm_s14", evals)
            self.assertIn("eval lafm_paper_s14", evals)
            self.assertNotIn("eval lafm_floor_s10", evals)
            steps = {j.args["steps"] for j in jobs if j.kind == "train" and not j.name.startswith("mt10/")}
            self.assertEqual(steps, {22273})
            self.assertTrue(any(j.kind == "field" for j in jobs) and any(j.kind == "keep" for j in jobs))


class Multimodal(unittest.TestCase):
    def test_every_policy_is_evaluated_at_every_step_count_on_the_same_start_states(self):
        with tempfile.TemporaryDirectory() as out:
            for p in ("mt10mm", "det", "wallmm"):
                os.makedirs(f"{out}/{p}/demos/meta")
                json.dump({"total_frames": 15116}, open(f"{out}/{p}/demos/meta/info.json", "w"))
            jobs = driver.mm_plan(out, mt10_frames=15116)
            trains = [j for j in jobs if j.kind == "train"]
            self.assertEqual(len(trains), 5 * 3 + 3 * 2 + 5 * 2 + 5 * 3 + 3)  # + the steering amendment's 3
            self.assertTrue(all(j.args["steps"] == 9000 for j in trains))
            evals = [j for j in jobs if j.kind == "eval" and "_k" in j.name]
            self.assertEqual(len(evals), 4 * (len(trains) - 3) + 3)  # the amendment: 10 steps only
            steer = [j for j in jobs if j.kind == "eval" and "_code" in j.name]
            self.assertEqual({(j.args["run"].rsplit("/", 1)[1], j.args["code"]) for j in steer},
                             {(f"{r}_s{s}", k) for r in driver.STEER for s in range(3) for k in range(3)})
            amend = next(j for j in trains if j.name == "mt10mm/train fm_lac_style_label_s0")
            self.assertIn('model.code_train="label"', amend.args["argv"])
            self.assertNotIn("codes_from", amend.args)
            first = min(i for i, j in enumerate(jobs) if "_style_label_s" in j.name)
            self.assertTrue(all("_style_label_s" in j.name for j in jobs[first:]))  # the amendment runs after the design's jobs
            self.assertEqual({j.args["benchmark_seed"] for j in jobs if j.kind == "eval"}, {driver.CONFIRM_EVAL_SEED})
            style = next(j for j in trains if j.name == "mt10mm/train lafm_style_s0")
            self.assertIn('data.label_column="style"', style.args["argv"])
            self.assertNotIn("codes_from", style.args)
            self.assertLess(max(i for i, j in enumerate(jobs) if j.kind == "train" and "_style_label_s" not in j.name), min(i for i, j in enumerate(jobs) if "/rtc " in j.name))
