"""The `swimbench` command line.  Names and JSON keys here are a contract."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import threading
import time

# MuJoCo picks its GL backend when first imported: the workbench renders offscreen.
os.environ.setdefault("MUJOCO_GL", "egl")

from sim.errors import SwimbenchError

# Kept here so `--help` needs no nlopt import; tests/test_tuning.py checks they agree with workbench.tuning.
TUNING_ALGORITHMS = ("sbplx", "cobyla", "bobyqa", "crs2", "esch", "isres")
DEFAULT_TUNING_ALGORITHM = "crs2"


class _Parser(argparse.ArgumentParser):
    """Bad usage is one line on stderr, never a usage dump or a traceback."""

    def error(self, message: str):  # noqa: D401 - argparse's name
        self.exit(2, f"{self.prog}: error: {message}\n")


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _positive(text: str) -> float:
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _non_negative(text: str) -> float:
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected zero or more, got {text!r}")
    return value


def _vector(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (three numbers separated by commas), got {text!r}")
    return tuple(_number(p) for p in parts)  # type: ignore[return-value]


def _whole(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected 1 or more, got {text!r}")
    return value


def _count(text: str) -> int:
    """A budget or number of runs: at least 4 (the tuner's and the hold-out's least)."""
    value = _whole(text)
    if value < 4:
        raise argparse.ArgumentTypeError(f"expected at least 4, got {text!r}")
    return value


def _number_list(text: str) -> list[float]:
    return [_positive(p) for p in text.split(",")]


def _add_fluid_options(p: argparse.ArgumentParser, with_flow: bool = True) -> None:
    p.add_argument("--fluid-density", type=_positive, metavar="RHO", help="kg/m^3 (default 1025, sea water)")
    p.add_argument("--torso-boost", type=_non_negative, metavar="L", default=3.0, help="lung air added to the chest, 0..3 L (default 3)")
    if with_flow:
        p.add_argument("--viscosity", type=_non_negative, metavar="MU", help="effective skin friction, N s/m^3")
        p.add_argument("--current", type=_vector, metavar="X,Y,Z", help="uniform current, m/s")
        p.add_argument("--r-min", type=_non_negative, help="eq. 5 ratio, streamlined")
        p.add_argument("--r-max", type=_non_negative, help="eq. 5 ratio, broadside")


def _fluid(args):
    from sim.fluid import FluidParams

    fluid = FluidParams()
    for option, attr in (("fluid_density", "density"), ("viscosity", "viscosity"), ("current", "current"), ("r_min", "r_min"), ("r_max", "r_max")):
        value = getattr(args, option, None)
        if value is not None:
            setattr(fluid, attr, value)
    return fluid


def _write_json(result: dict, target: str | None) -> None:
    text = json.dumps(result, indent=2)
    if target in (None, "-"):
        print(text)
        return
    try:
        with open(target, "w") as f:
            f.write(text + "\n")
    except OSError as e:
        raise SwimbenchError(f"{target}: cannot write the JSON: {e.strerror}") from None


def cmd_model(args) -> dict:
    from sim.model_facts import model_facts

    return model_facts(fluid_density=args.fluid_density or 1025.0, torso_boost_l=args.torso_boost)


def cmd_simulate(args) -> dict:
    from sim.simulation import Simulation
    from sim.stroke import load_stroke, resolve_stroke

    from sim.steering import parse_rules, parse_weights
    from sim.targets import parse_target

    stroke = load_stroke(resolve_stroke(args.stroke))
    sim = Simulation(
        stroke, fluid=_fluid(args), torso_boost_l=args.torso_boost, target=parse_target(args.target),
        layers=args.layers, rules=parse_rules(args.rules),
        fixed_weights=parse_weights(args.weights) if args.weights else None, policy_name=args.policy,
    )  # fmt: skip
    start = time.perf_counter()
    record = sim.run(args.seconds)
    wall = time.perf_counter() - start
    if args.record:
        record.save(args.record)
    result = sim.metrics(wall)
    if sim.divergence is not None:
        result["divergence"] = sim.divergence.message()
        print(f"swimbench simulate: {sim.divergence.message()}", file=sys.stderr)
    return result


def cmd_drag(args) -> dict:
    from sim.towing import towed_drag

    speeds = args.speeds
    drag = towed_drag(speeds, fluid=_fluid(args), torso_boost_l=args.torso_boost)
    return {"speeds_mps": speeds, "drag_n": drag, "narita_2017_n": [23.5 * v * v for v in speeds]}


class _Progress:
    """Progress of long work on stderr: one line redrawn on a terminal; in a log, a line at
    every tenth of the work.  `done` is a fraction; `text` says how far it is."""

    def __init__(self, command: str) -> None:
        self.command = command
        self.terminal = sys.stderr.isatty()
        self.shown = None  # the last text on a terminal, the last tenth in a log
        self.open_line = False  # a redrawn line not yet ended
        self.lock = threading.Lock()  # the tuner reports from its worker threads

    def __call__(self, done: float, text: str) -> None:
        with self.lock:
            if self.terminal:
                if text != self.shown:
                    self.shown, self.open_line = text, done < 1.0
                    print(f"\rswimbench {self.command}: {text}", end="" if self.open_line else "\n", file=sys.stderr, flush=True)
            elif self.shown is None or int(10 * done) > self.shown:
                self.shown = int(10 * done)
                print(f"swimbench {self.command}: {text}", file=sys.stderr, flush=True)

    def finish(self) -> None:
        """End a redrawn line the work stopped short of (a tuner that met its goals early)."""
        if self.open_line:
            print(file=sys.stderr)
            self.open_line = False


def _progress(command: str):
    """report(done, total) for work counted in simulations."""
    show = _Progress(command)
    return lambda done, total: show(done / total, f"{done}/{total} simulations")


def cmd_calibrate(args) -> dict:
    from sim.stroke import load_stroke, resolve_stroke, save_stroke
    from workbench.calibration import calibrate

    source = resolve_stroke(args.stroke)
    stroke = load_stroke(source)
    stroke.calibration = calibrate(stroke, progress=_progress("calibrate"))
    out = args.out or source
    save_stroke(stroke, out)
    table = stroke.calibration["turn_deg"]
    return {"stroke": str(out), "speeds_mps": stroke.calibration["speeds_mps"], "weights": stroke.calibration["weights"],
            "turn_at_weight_1_deg": {name: [row[-1] for row in rows] for name, rows in table.items()}}  # fmt: skip


def _new_path(out: str, source):
    """Where a command that derives a stroke writes it: never silently over an existing file."""
    from pathlib import Path

    from sim.stroke import SUFFIX

    path = Path(out)
    if path.exists() and path.resolve() == Path(source).resolve():
        raise SwimbenchError(f"{out}: is the input stroke; choose another --out so the original stays as it was")
    if path.exists():
        raise SwimbenchError(f"{out}: already exists; choose a new --out path or remove the file first")
    if not path.name.endswith(SUFFIX):
        raise SwimbenchError(f"{out}: expected a name ending in {SUFFIX}")
    return path


def cmd_tune(args) -> dict:
    from sim.stroke import load_stroke, resolve_stroke, save_stroke
    from workbench.goals import resolve_goals
    from workbench.tuning import Tuner

    source = resolve_stroke(args.stroke)
    out = _new_path(args.out, source)
    goals = resolve_goals(args.goal, args.goals)
    stroke = load_stroke(source)
    show = _Progress("tune")
    progress = None if args.quiet else lambda done, total, best: show(done / total, f"{done}/{total} evaluations, best score {best:.3f}")
    tuner = Tuner(args.algorithm, budget=args.budget, seed=args.seed, progress=progress).fit(stroke, goals)
    show.finish()
    if tuner.interrupted_:
        print(f"swimbench tune: interrupted; writing the best of {tuner.evaluations_} evaluations", file=sys.stderr)
    save_stroke(tuner.tuned_stroke(), out)
    return {
        "stroke": str(out),
        "achieved": tuner.achieved_,
        "evaluations": tuner.evaluations_,
        "wall_seconds": round(tuner.wall_seconds_, 3),
        "best_params": tuner.best_params_,
        "best_score": tuner.best_score_,
        "algorithm": tuner.algorithm,
        "interrupted": tuner.interrupted_,
        "history": tuner.history_,
    }


def cmd_steering(args) -> dict:
    from sim.stroke import load_stroke, resolve_stroke
    from workbench.steering_check import check_steering, plot, summary

    stroke = load_stroke(resolve_stroke(args.stroke))
    runs = check_steering(stroke, args.distances, args.bearings, args.seconds, progress=_progress("steering"))
    if args.plot:
        plot(runs, stroke.name, args.seconds, args.plot)
    return {"stroke": stroke.name, "summary": summary(runs), "runs": [r.to_dict() for r in runs], "plot": args.plot}


def cmd_identify(args) -> dict:
    from sim.stroke import load_stroke, resolve_stroke, save_stroke
    from workbench.identification import equations, identify

    source = resolve_stroke(args.stroke)
    stroke = load_stroke(source)
    model = identify(stroke, runs=args.runs, cycles=args.cycles, seed=args.seed, progress=_progress("identify"))
    stroke.per_cycle["model"] = model
    if args.use:
        stroke.per_cycle["policy"] = "model"
    out = args.out or source
    save_stroke(stroke, out)
    return {"stroke": str(out), "r2": model["r2"], "terms": equations(model), "samples": model["method"]["samples"], "policy": stroke.per_cycle["policy"]}


def cmd_reproduce(args) -> dict:
    from workbench.experiments import EXPERIMENTS, reproduce

    names = args.figures or list(EXPERIMENTS)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise SwimbenchError(f"unknown experiment {', '.join(unknown)}; expected some of {', '.join(EXPERIMENTS)}")
    return reproduce(names, args.out, progress=lambda done, total: print(f"swimbench reproduce: {done}/{total} figures", file=sys.stderr))


def _size(text: str) -> tuple[int, int]:
    width, sep, height = text.partition("x")
    try:
        size = (int(width), int(height))
    except ValueError:
        size = (0, 0)
    if not sep or min(size) < 64:
        raise argparse.ArgumentTypeError(f"expected WxH in pixels, at least 64x64, got {text!r}")
    return size


def cmd_screenshot(args) -> dict:
    from workbench.ui.app import screenshot

    out = screenshot(args.out, stroke=args.stroke, seconds=args.seconds, size=args.size)
    return {"screenshot": str(out), "stroke": args.stroke, "seconds": args.seconds, "size": list(args.size)}


def _roi(text: str) -> tuple[int, int, int, int]:
    try:
        x, y, w, h = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,W,H (whole pixels), got {text!r}") from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"the region needs a positive width and height, got {text!r}")
    return x, y, w, h


def cmd_compare(args) -> dict:
    from sim.stroke import load_stroke, resolve_stroke
    from workbench.video.clip import open_clip
    from workbench.video.compare import compare, write_comparison_video
    from workbench.video.tracking import parse_track, save_csv, track_point

    stroke = load_stroke(resolve_stroke(args.stroke))
    if args.csv and not args.track:
        raise SwimbenchError("--csv writes a tracked point's path: give the point with --track X,Y[@T]")
    clip = open_clip(args.video, fps=args.fps)
    scale = clip.scale
    roi = tuple(round(v * scale) for v in args.roi) if args.roi else None

    def stage(fraction: float, what: str) -> None:
        print(f"swimbench compare: {what}", file=sys.stderr, flush=True)

    track = None
    if args.track:
        point, at = parse_track(args.track)
        stage(0.0, "tracking the point")
        track = track_point(clip, (point[0] * scale, point[1] * scale), at, method=args.tracker)
    comparison, replay = compare(clip, stroke, track=track, sim_point=args.sim_point, roi=roi, progress=stage)
    result = comparison.result
    if args.csv:
        result["csv"] = str(save_csv(track, args.csv, scale))
    if args.out_video:
        stage(0.9, "writing the comparison video")
        result["out_video"] = str(write_comparison_video(comparison, replay, args.out_video))
    replay.close()
    return result


def cmd_bench(args) -> dict:
    from workbench.bench import bench

    result = bench(args.stroke, seconds=args.seconds)
    if args.tuning:
        from workbench.bench import tuning_throughput

        result.update(tuning_throughput(args.stroke))
    if args.gui:
        from workbench.ui.app import benchmark

        result.update(benchmark(stroke=args.stroke))
    return result


def _fraction_progress(command: str):
    """report(fraction) for work that reports a fraction done."""
    show = _Progress(command)
    return lambda fraction: show(fraction, f"{int(100 * fraction)}%")


EXPORT_FORMATS = ("gltf", "glb", "bvh", "mjcf", "csv")  # workbench.export.FORMATS, named here to keep --help quick


def cmd_export(args) -> dict:
    from sim.steering import parse_weights
    from sim.stroke import load_stroke, resolve_stroke
    from workbench.export import export_stroke

    stroke = load_stroke(resolve_stroke(args.stroke))
    weights = parse_weights(args.weights) if args.weights else None
    motion = export_stroke(stroke, args.format, args.out, seconds=args.seconds, fps=args.fps, kinematic=args.kinematic,
                           weights=weights, progress=_fraction_progress("export"))  # fmt: skip
    return {"out": str(args.out), "format": args.format, "stroke": stroke.name, "source": "kinematic" if args.kinematic else "simulation",
            "frames": len(motion.time), "fps": motion.fps, "seconds": float(motion.time[-1]), "looping": motion.looping}  # fmt: skip


def cmd_import(args) -> dict:
    from sim.stroke import save_stroke
    from workbench.export.importer import import_clip

    stroke = import_clip(args.clip, mapping_path=args.map, period_s=args.period, keys=args.keys, every=args.every, name=args.name,
                         tolerance_deg=args.tolerance)  # fmt: skip
    save_stroke(stroke, args.out)
    return {"out": str(args.out), "stroke": stroke.name, "period_s": stroke.period_s, "tracks": len(stroke.basic),
            "keys": sum(len(t.keys) for t in stroke.basic.values())}  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="swimbench", description="Design, simulate and tune swim strokes (Yang, Laszlo and Singh 2004).")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    p = sub.add_parser("model", help="facts of the swimmer model")
    _add_fluid_options(p, with_flow=False)
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_model)

    p = sub.add_parser("simulate", help="swim a stroke and print its metrics")
    p.add_argument("stroke", metavar="STROKE", help="a stroke file or a shipped stroke's name")
    p.add_argument("--seconds", type=_positive, default=20.0)
    _add_fluid_options(p)
    p.add_argument("--json", metavar="PATH", default="-")
    p.add_argument("--record", metavar="PATH", help="save the time series (.npz)")
    p.add_argument("--target", default="none", metavar="none|point:X,Y,Z|line:SPEED|figure8:W,H,PERIOD|PATH.csv")
    p.add_argument("--layers", default="full", choices=("basic", "cycle", "full"), help="control layers in use (default full)")
    p.add_argument("--rules", default="palm,reach", metavar="palm,reach|palm|reach|none", help="continuous rules in use")
    p.add_argument("--weights", metavar="NAME=W[,NAME=W...]", help="fixed per-cycle weights every cycle, overriding the target policy")
    p.add_argument("--policy", choices=("calibration", "model", "fixed"), help="how the per-cycle layer chooses weights (default: the stroke's)")
    p.set_defaults(run=cmd_simulate)

    p = sub.add_parser("drag", help="passive drag of the swimmer towed in a streamlined glide")
    p.add_argument("--speeds", type=_number_list, default=[0.9, 1.2, 1.5], metavar="V1,V2,...")
    _add_fluid_options(p)
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_drag)

    p = sub.add_parser("calibrate", help="calibrate the per-cycle layer: weight against turn, written into the stroke file")
    p.add_argument("stroke", metavar="STROKE")
    p.add_argument("--out", metavar="PATH", help="write the calibrated stroke here (default: over the input file)")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_calibrate)

    p = sub.add_parser("tune", help="tune weights and timing to meet turning, drift, speed and rate goals; writes a new stroke")
    p.add_argument("stroke", metavar="STROKE")
    p.add_argument("--goal", metavar="NAME=V[,NAME=V...]", help="e.g. yaw_left=30,pitch_drift=3,speed=0.9,rate=40 (see docs/tuning.md)")
    p.add_argument("--goals", metavar="FILE", help="goals as a JSON object; --goal overrides it")
    p.add_argument("--algorithm", default=DEFAULT_TUNING_ALGORITHM, choices=TUNING_ALGORITHMS)
    p.add_argument("--budget", type=_count, default=150, metavar="N", help="most simulations to run (default 150)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", metavar="PATH", required=True, help="the tuned stroke, a new file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_tune)

    p = sub.add_parser("identify", help="fit a per-cycle turning model (pysindy) and store it in the stroke file")
    p.add_argument("stroke", metavar="STROKE")
    p.add_argument("--out", metavar="PATH", help="write the stroke with its model here (default: over the input file)")
    p.add_argument("--runs", type=_count, default=60, metavar="N", help="simulations, a quarter held out (default 60)")
    p.add_argument("--cycles", type=_whole, default=4, metavar="N", help="measured cycles per simulation (default 4)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--use", action="store_true", help="also make the model the stroke's per-cycle policy")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_identify)

    p = sub.add_parser("steering", help="swim from rest to fixed targets all around: does the stroke steer every way?")
    p.add_argument("stroke", metavar="STROKE")
    p.add_argument("--distances", type=_number_list, default=[4.0, 6.0], metavar="D1,D2,...", help="metres (default 4,6)")
    p.add_argument("--bearings", type=_number_list, default=[30.0, 60.0, 90.0, 120.0, 150.0], metavar="B1,B2,...",
                   help="degrees off ahead, each on both sides (default 30,60,90,120,150)")  # fmt: skip
    p.add_argument("--seconds", type=_positive, default=30.0, help="each swim's length (default 30)")
    p.add_argument("--plot", metavar="PNG", help="the paths from above, each to its target")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_steering)

    p = sub.add_parser("reproduce", help="reproduce the paper's experiments as DIR/figN.png and figN.json")
    p.add_argument("figures", nargs="*", metavar="FIG", help="fig7 fig11 fig13 fig14 fig15 fig16 (default: all)")
    p.add_argument("--out", metavar="DIR", required=True)
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_reproduce)

    p = sub.add_parser("export", help="bake a stroke's motion and write it as glTF, GLB, BVH, MuJoCo MJCF or CSV")
    p.add_argument("stroke", metavar="STROKE")
    p.add_argument("--format", required=True, choices=EXPORT_FORMATS, metavar="|".join(EXPORT_FORMATS))
    p.add_argument("--out", metavar="PATH", required=True)
    p.add_argument("--seconds", type=_positive, help="duration (default: one cycle with --kinematic, else four cycles)")
    p.add_argument("--fps", type=_positive, default=30.0, help="frames per second (default 30)")
    p.add_argument("--kinematic", action="store_true", help="the stroke's desired pose, pelvis held still, instead of a simulation run")
    p.add_argument("--weights", metavar="NAME=W[,NAME=W...]", help="fixed per-cycle perturbation weights")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_export)

    p = sub.add_parser("import", help="key poses from a BVH or glTF clip into a stroke file")
    p.add_argument("clip", metavar="CLIP", help="a .bvh, .gltf or .glb file")
    p.add_argument("--out", metavar="STROKE", required=True, help="the stroke file to write")
    p.add_argument("--map", metavar="FILE", help="joint mapping file (default: the shipped one for common skeleton names)")
    p.add_argument("--period", type=_positive, metavar="S", help="seconds of the clip that make one cycle (default: the whole clip)")
    p.add_argument("--keys", choices=("extremes", "every"), default="extremes", help="key each curve's extremes (and where needed), or every Nth frame")
    p.add_argument("--every", type=_whole, default=1, metavar="N", help="with --keys every: key every Nth frame")
    p.add_argument("--tolerance", type=_positive, default=0.1, metavar="DEG", help="with --keys extremes: add keys until the curve is this close to every frame (default 0.1)")
    p.add_argument("--name", help="the stroke's name (default: the clip's file name)")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_import)

    p = sub.add_parser("open", help="open a stroke in the workbench")
    p.add_argument("file", metavar="FILE")

    p = sub.add_parser("screenshot", help="render the whole workbench window offscreen to a PNG")
    p.add_argument("--out", metavar="PNG", required=True)
    p.add_argument("--stroke", default="breaststroke")
    p.add_argument("--seconds", type=_non_negative, default=5.0, help="simulated seconds before the shot")
    p.add_argument("--size", type=_size, default=(1400, 900), metavar="WxH")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_screenshot)

    p = sub.add_parser("compare", help="reference swim video against the simulated stroke: stroke rate, phase offset, path error")
    p.add_argument("video", metavar="VIDEO", help="a video file (mp4, avi, mov) or a folder of frames")
    p.add_argument("--stroke", default="breaststroke", help="the stroke to compare with (default breaststroke)")
    p.add_argument("--fps", type=_positive, metavar="F", help="the footage's real frame rate, overriding the file's (high-speed footage)")
    p.add_argument("--track", metavar="X,Y[@T]", help="track the point at pixel X,Y of the frame at T seconds (a hand, the head)")
    p.add_argument("--sim-point", default="hand_r", metavar="SEGMENT", help="the swimmer's segment matching the tracked point (default hand_r)")
    p.add_argument("--tracker", choices=("csrt", "template"), help="point tracker (default csrt when OpenCV has it)")
    p.add_argument("--roi", type=_roi, metavar="X,Y,W,H", help="measure the motion only in this region (pixels)")
    p.add_argument("--out-video", metavar="PATH", help="write simulation | reference side by side (.mp4 or .avi)")
    p.add_argument("--csv", metavar="PATH", help="write the tracked path as CSV (time, x, y)")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_compare)

    p = sub.add_parser("bench", help="time the closed loop against a bare MuJoCo step")
    p.add_argument("--stroke", default="breaststroke")
    p.add_argument("--seconds", type=_positive, default=4.0)
    p.add_argument("--gui", action="store_true", help="also time the workbench window: frames per second and real-time factor")
    p.add_argument("--tuning", action="store_true", help="also measure tuning evaluations per second, on one thread and on every core")
    p.add_argument("--json", metavar="PATH", default="-")
    p.set_defaults(run=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    prefix = f"swimbench {args.command}" if args.command else "swimbench"
    try:
        if args.command in (None, "open"):
            from sim.stroke import resolve_stroke
            from workbench.ui.app import run

            return run(str(resolve_stroke(args.file)) if args.command == "open" else None)
        result = args.run(args)
        _write_json(result, args.json)
    except SwimbenchError as e:
        print(f"{prefix}: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted", file=sys.stderr)
        return 130
    return 1 if result.get("diverged") else 0


if __name__ == "__main__":
    sys.exit(main())
