"""Subcommands of stages 1-2: ``extract``, ``import-trajectory``, ``refine`` and ``learn``."""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from binomap_core import plugins
from binomap_core.errors import InputError, OutputExistsError
from binomap_core.io import load_model, save_model, write_json
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.cli.common import CommandResult, add_output_options, hyper_values, progress
from binomap_core.stages.arm_use import ARM_CHOICES, ArmChoice, ArmUse
from binomap_core.stages.contact import SCHEDULES
from binomap_core.stages.trajectories import CoarseTrajectory
from binomap_core.verifiers import ContactVerifier, Verdict, VerificationContext


def _coarse_summary(coarse: CoarseTrajectory) -> dict[str, Any]:
    return {
        "kind": coarse.kind,
        "source": coarse.source,
        "t_s": coarse.t_s,
        "t_e": coarse.t_e,
        "frames": len(coarse.frame_times),
        "valid_frames": {arm: sum(getattr(coarse, f"{arm}_valid")) for arm in ("left", "right")},
        "rejections": coarse.rejections,
        "relabelled": coarse.relabelled,
        "object_cloud_points": 0 if coarse.object_cloud is None else len(coarse.object_cloud),
    }


def _coarse_result(coarse: CoarseTrajectory, seconds: float) -> CommandResult:
    data = {**_coarse_summary(coarse), "timings_s": {"stage1": seconds}}
    valid = data["valid_frames"]
    text = (
        f"coarse trajectory {coarse.t_s:.2f}-{coarse.t_e:.2f} s: {valid['left']} left / {valid['right']} right "
        f"valid frames of {data['frames']}; rejected {coarse.rejections}"
    )
    return CommandResult(data, text, write_out=lambda p, force: save_model(coarse, p, force=force))


def _extract(args: argparse.Namespace) -> CommandResult:
    from binomap_core.demo.loader import load_demo
    from binomap_core.runtime.demo_object import extract_demo
    from binomap_core.stages.extract import ExtractSettings

    start = time.perf_counter()
    coarse, _ = extract_demo(
        load_demo(args.demo), ExtractSettings(map_points=not args.no_map_points), args.perception
    )
    return _coarse_result(coarse, time.perf_counter() - start)


def _import(args: argparse.Namespace) -> CommandResult:
    from binomap_core.stages.real_import import ImportSettings, import_trajectory_csv

    start = time.perf_counter()
    coarse = import_trajectory_csv(args.csv, ImportSettings(max_gap_s=args.max_gap))
    return _coarse_result(coarse, time.perf_counter() - start)


def _arm_use(coarse: CoarseTrajectory, choice: ArmChoice) -> ArmUse:
    from binomap_core.models import SkillCategory
    from binomap_core.stages.arm_use import select_arms

    if coarse.skill is None:
        return select_arms(coarse, choice, bimanual=None)
    skill = plugins.get("skill", coarse.skill)
    return select_arms(
        coarse, choice, bimanual=skill.category is not SkillCategory.SINGLE_ARM, primary_arm=skill.primary_arm
    )


def _refine(args: argparse.Namespace) -> CommandResult:
    from binomap_core.runtime.learn import skill_settings
    from binomap_core.stages.plots import plot_refinement
    from binomap_core.stages.refine import refine
    from binomap_core.stages.tally import arm_tally

    start = time.perf_counter()
    loaded_coarse = load_model(CoarseTrajectory, args.coarse)
    use = _arm_use(loaded_coarse, args.arms)
    coarse = use.coarse
    loaded = time.perf_counter()
    declared = skill_settings(coarse.skill)
    settings = replace(
        declared,
        smooth_points=not args.no_smooth_points,
        smooth_pose=not args.no_smooth_pose,
        n_anchors=declared.n_anchors if args.anchors is None else args.anchors,
        rate_hz=args.rate,
    )
    result = refine(coarse, settings)
    done = time.perf_counter()
    report = {
        "source": coarse.source,
        "arms": {
            arm: {**result.reports[arm].as_dict(), **arm_tally(coarse, arm).as_dict()}
            for arm in result.refined.arms()
        },
        "idle_arms": {arm: {"tracked_span": seen, "frames": use.frames} for arm, seen in use.idle.items()},
        "samples": len(result.refined.times),
        "settings": settings.as_hyperparameters(),
        "timings_s": {"load": loaded - start, "stage2": done - loaded},
    }
    if args.report is not None:
        write_json(args.report, report, force=args.force)

    def write_out(path: Path, force: bool) -> None:
        save_model(result.refined, path, force=force)
        plot_refinement(coarse, result.refined, path.with_suffix(".png"), force=force, title=coarse.source)

    lines = [
        f"{arm}: max step {r['max_position_step_m'] * 1000:.1f} mm, {r['max_orientation_step_deg']:.2f} deg; "
        f"end deviation {r['end_deviation_m'] * 1000:.1f} mm"
        for arm, r in ((a, rep.as_dict()) for a, rep in result.reports.items())
    ]
    lines += [
        f"{arm}: idle or lost (poses span {seen} of {use.frames} frames), not refined"
        for arm, seen in use.idle.items()
    ]
    return CommandResult(report, "\n".join(lines), write_out=write_out)


class _Progress(ContactVerifier):
    """Advances a progress bar around another verifier's calls."""

    def __init__(self, inner: ContactVerifier, total: int) -> None:
        self.name = inner.name
        self.inner = inner
        self.bar = iter(progress(range(total), total=total, desc=f"contact adjustment ({inner.name})"))

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        """The inner verdict; one step of the bar."""
        next(self.bar, None)
        return self.inner.verify(candidate, context)


def _learn(args: argparse.Namespace) -> CommandResult:
    from binomap_core.runtime.cli.objects_cmd import parse_size
    from binomap_core.runtime.learn import LearnSettings, learn
    from binomap_core.runtime.learn_truth import ground_truth_report
    from binomap_core.runtime.sim_verifier import SimVerifier
    from binomap_core.stages.plots import plot_refinement

    if args.out is None:
        raise InputError("binomap learn needs --out primitive.json", field="--out")
    report_path: Path = args.report or args.out.with_suffix(".report.json")
    plot_path = args.out.with_suffix(".png")
    if not args.force:
        for path in (args.out, report_path, plot_path):
            if path.exists():
                raise OutputExistsError(path)
    hyper = hyper_values(args.hyper)
    if args.max_iterations is not None:
        hyper["max_iterations"] = args.max_iterations
    if args.workers < 1:
        raise InputError("--workers must be at least 1", field="--workers")
    inner: ContactVerifier = plugins.get("contact_verifier", args.verifier)
    if args.workers > 1:
        if not isinstance(inner, SimVerifier):
            raise InputError("--workers applies to the sim verifier only", field="--workers")
        inner = inner.with_workers(args.workers)
    total = int(args.max_iterations or 10)
    verifier = _Progress(inner, total)
    try:
        result = learn(
            args.demo,
            verifier,
            robot=args.robot,
            category=args.object,
            size=None if args.size is None else parse_size(args.size),
            settings=LearnSettings(
                hyperparameters=hyper,
                seed=args.seed,
                perception=args.perception,
                base_cloud=args.base_cloud,
                contact_schedule=args.contact_schedule,
            ),
        )
    finally:
        close = getattr(inner, "close", None)
        if callable(close):
            close()
    report = {
        **result.report,
        "files": {"primitive": str(args.out), "report": str(report_path), "plot": str(plot_path)},
    }
    truth = ground_truth_report(args.demo, result)
    if truth is not None:
        report["ground_truth"] = truth

    def write_out(path: Path, force: bool) -> None:
        save_model(result.primitive, path, force=force)
        plot_refinement(result.coarse, result.refined.refined, plot_path, force=force, title=str(args.demo))
        write_json(report_path, report, force=force)

    steps = result.adjustment.steps
    verdict = "succeeded" if result.adjustment.success else "did not succeed"
    chosen = next((s for s in steps if s.success), steps[-1])  # a kept candidate is not the last one
    text = (
        f"learned {result.primitive.skill} ({report['task_pair']}): contact adjustment {verdict} after "
        f"{len(steps)} iteration(s) (k = {chosen.k}: d_k = {chosen.distance_m * 1000:.2f} mm, "
        f"s_k = {chosen.scale:.3f}); {report['timings_s']['total']:.1f} s"
    )
    if chosen is not steps[-1]:
        text += f"\nkept candidate k = {chosen.k}: {chosen.reason}"
    if not result.adjustment.success:
        outcomes = "; ".join(f"d = {s.distance_m * 1000:.2f} mm: {s.reason}" for s in steps)
        text += f"\nthe candidates failed as: {outcomes}"
    if truth is not None:
        place = truth["object"]["placement_error"]
        sizes = ", ".join(f"{k} {v * 1000:+.1f}" for k, v in truth["object"]["size_error_m"].items())
        text += (
            f"\nvs ground truth: raw {truth['raw']['position_rmse_m'] * 1000:.1f} mm / "
            f"{truth['raw']['orientation_rmse_deg']:.1f} deg, refined "
            f"{truth['refined']['position_rmse_m'] * 1000:.1f} mm / {truth['refined']['orientation_rmse_deg']:.1f} deg;"
            f" object size {sizes} mm, placement {place['x_m'] * 1000:+.1f}, {place['y_m'] * 1000:+.1f} mm,"
            f" {place['yaw_deg']:+.1f} deg"
        )
        if "grip" in truth:
            text += (
                f"\nthe grip rule moves the refined hands to {truth['grip']['position_rmse_m'] * 1000:.1f} mm / "
                f"{truth['grip']['orientation_rmse_deg']:.1f} deg from the demonstrated path, on purpose"
            )
    return CommandResult(report, text, write_out=write_out, exit_code=0 if result.adjustment.success else 1)


def _perception_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--perception",
        default="geometric",
        help="perception backend that segments the object at t_s: geometric (default) or vlm",
    )


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``extract``, ``import-trajectory``, ``refine`` and ``learn``."""
    p = sub.add_parser("extract", help="stage 1: a demo folder -> coarse trajectory")
    p.add_argument("demo", type=Path, help="the demo folder (holding demo.json)")
    p.add_argument("--no-map-points", action="store_true", help="ablation: use the tracker's 3D, not depth")
    _perception_option(p)
    add_output_options(p, "write the coarse trajectory (JSON) here")
    p.set_defaults(handler=_extract)

    p = sub.add_parser(
        "import-trajectory", help="import a real 21-column trajectory CSV as a coarse trajectory"
    )
    p.add_argument("csv", type=Path)
    p.add_argument(
        "--max-gap",
        type=float,
        default=0.4,
        help="longest run of missing time within a hand's track that refine may bridge [s]; detections"
        " beyond a longer gap are dropped and reported as unbridged (default 0.4)",
    )
    add_output_options(p, "write the coarse trajectory (JSON) here")
    p.set_defaults(handler=_import)

    p = sub.add_parser("refine", help="stage 2: smooth a coarse trajectory onto one uniform timeline")
    p.add_argument("coarse", type=Path, help="a coarse_trajectory file")
    p.add_argument("--report", type=Path, help="write the JSON report (step figures, timings) here")
    p.add_argument(
        "--anchors",
        type=int,
        help="intermediate anchor frames n (default: the demonstrated skill's, else 3 as in the paper;"
        " learn also applies the task pair's: the face-down basket 22, the bowl flip 8)",
    )
    p.add_argument("--rate", type=float, default=0.0, help="output rate [Hz] (default: the recording's fps)")
    p.add_argument(
        "--arms",
        choices=ARM_CHOICES,
        default="auto",
        help="arms to refine: auto (default: a hand whose poses span under 25%% of the frames is idle and left"
        " out, unless the demonstrated skill uses both hands: then an error), both (both required),"
        " left or right (a single-arm demonstration)",
    )
    p.add_argument("--no-smooth-points", action="store_true", help="ablation: no plane fit / B-spline")
    p.add_argument("--no-smooth-pose", action="store_true", help="ablation: no anchors / SLERP")
    add_output_options(p, "write the refined trajectory (JSON) here, and its plot beside it (.png)")
    p.set_defaults(handler=_refine)

    p = sub.add_parser("learn", help="stages 1-2 and the contact adjustment: a demo folder -> primitive")
    p.add_argument("demo", type=Path, help="the demo folder (holding demo.json)")
    p.add_argument(
        "--robot", default="dual_panda", help="robot embodiment the verifier runs (default: dual_panda)"
    )
    p.add_argument("--verifier", default="sim", help="contact verifier plugin: sim (default) or manual")
    p.add_argument("--object", help="object category (default: the demo's object_category)")
    p.add_argument(
        "--size",
        help="instance name or k=v,... size parameters [m], when known (default: estimated from the demo)",
    )
    _perception_option(p)
    p.add_argument(
        "--base-cloud",
        choices=("completed", "segmented"),
        default="completed",
        help="o_base: the fitted instance as the robot's cameras see it (completed, default) or the "
        "demo's single view (segmented)",
    )
    p.add_argument(
        "--max-iterations", type=int, help="k_max of the contact adjustment (default: the skill's)"
    )
    p.add_argument(
        "--hyper",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a hyperparameter over the skill's and the task pair's, VALUE in JSON (face_grip=true, "
        "d1_m=0.004); repeatable",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the verifier's trials (default: 0)")
    p.add_argument(
        "--contact-schedule",
        choices=SCHEDULES,
        default="monotone",
        help="how the contact adjustment picks the next distance: monotone (Eq. 4, every failure narrows the gap;"
        " default) or bracket (an over-compression widens it, a push past the target widens it by the"
        " overshoot, other failures narrow it, then bisection)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="processes the sim verifier runs a candidate's rollouts in; the result is the same (default 1)",
    )
    p.add_argument("--report", type=Path, help="the JSON report (default: beside --out, .report.json)")
    add_output_options(p, "write the primitive (JSON) here, and the refinement plot beside it (.png)")
    p.set_defaults(handler=_learn)
