"""Soak: the daemon (`baxter-guard run --source ros`) fed a recording, looped, at a fixed rate (30 Hz)
for N minutes, against a ROS master of its own on 127.0.0.1. Every --report-every seconds it prints
the daemon's RSS, the latency (a frame's stamp to its results received on /baxter_guard/obstacles)
p50/p99 over the last interval, and the frames processed, dropped (replaced before the loop took
them), rejected and lost in transport; at the end a JSON summary (also written to --json).

    python tools/soak.py --minutes 10                     # simulates hand_passing (60 frames) first
    python tools/soak.py --minutes 1 --recording rec/hand_passing --json soak.json

This process is the robot and the camera: a rospy node publishing the recording's joint states
and depth images, stamped with the wall clock when sent. The exit code is 0 when the daemon ran
to the end (the figures are for the caller to judge), 1 otherwise."""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

DEPTH_TOPIC = "/camera/depth/image_raw"
JOINT_STATES_TOPIC = "/robot/joint_states"
RESULTS_TOPIC = "/baxter_guard/obstacles"  # one PointCloud2 a processed frame, stamped with the frame's stamp
CLI = [sys.executable, "-c", "from baxter_guard.cli import main; main()"]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="how long the frames flow (default 10)")
    parser.add_argument("--recording", type=Path, help="recording to loop (default: simulate hand_passing, 60 frames)")
    parser.add_argument("--rate", type=float, default=30.0, help="frames a second (default 30)")
    parser.add_argument("--report-every", type=float, default=10.0, help="seconds between report lines (default 10)")
    parser.add_argument(
        "--warmup", type=float, default=20.0, help="seconds after which RSS growth and drops are counted (default 20)"
    )
    parser.add_argument("--json", type=Path, help="write the summary here too")
    args = parser.parse_args(argv)
    if args.minutes <= 0 or args.rate <= 0 or args.report_every <= 0 or args.warmup < 0:
        parser.error(f"--minutes, --rate and --report-every must be > 0 and --warmup >= 0, got {vars(args)}")
    return args


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS:")) / 1024


def cpu_seconds(pids: list[int]) -> tuple[float, float]:
    """(CPU seconds the whole machine was busy, CPU seconds of `pids` and their threads) so far."""
    tick = os.sysconf("SC_CLK_TCK")
    with open("/proc/stat") as stat:
        fields = [int(v) for v in stat.readline().split()[1:]]
    busy = sum(fields) - fields[3] - fields[4]  # all but idle and iowait
    own = 0
    for pid in pids:
        with open(f"/proc/{pid}/stat") as stat:
            values = stat.read().rsplit(")", 1)[1].split()
        own += int(values[11]) + int(values[12])  # utime, stime
    return busy / tick, own / tick


def machine() -> dict:
    model = "unknown"
    with open("/proc/cpuinfo") as cpuinfo:
        for line in cpuinfo:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    with open("/proc/meminfo") as meminfo:
        memory_kb = int(meminfo.readline().split()[1])
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "memory_gb": round(memory_kb / 2**20, 1),
        "kernel": platform.release(),
        "python": platform.python_version(),
    }


def percentiles(values_ms: list[float]) -> dict:
    if not values_ms:
        return {"p50": None, "p99": None}
    a = np.asarray(values_ms)
    return {"p50": round(float(np.percentile(a, 50)), 2), "p99": round(float(np.percentile(a, 99)), 2)}


def median(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return round(float(np.median(kept)), 2) if kept else None


def simulate(directory: Path) -> Path:
    recording = directory / "hand_passing"
    print(f"simulating hand_passing (60 frames) into {recording} ...", flush=True)
    subprocess.run(
        [*CLI, "simulate", "hand_passing", "-o", str(recording), "--frames", "60"],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return recording


def daemon_inputs(directory: Path, recording, rate_hz: float) -> list[str]:
    """guard.toml (the recording's robot and camera, at `rate_hz`: the watchdog's frame period) and
    calibration.json (its T_camera_base)."""
    from baxter_guard.calibration import Calibration

    meta, fps = recording.meta, max(1, round(rate_hz))
    camera = "\n".join(
        f"{k} = {getattr(meta, k)!r}" for k in ("width", "height", "fx", "fy", "cx", "cy", "depth_unit_m")
    )
    (directory / "guard.toml").write_text(f'[robot]\nname = "{meta.robot}"\n[camera]\n{camera}\nfps = {fps}\n')
    calibration = Calibration(T_camera_base=meta.T_camera_base, residuals_m=np.zeros(4), rms_m=0.0, method="rigid")
    (directory / "calibration.json").write_text(json.dumps(calibration.to_json()))
    return ["--config", str(directory / "guard.toml"), "--calibration", str(directory / "calibration.json")]


class DaemonLog:
    """The daemon's JSON log lines, read on a thread: metrics lines, and the rest for errors."""

    def __init__(self, process: subprocess.Popen):
        self.metrics: list[dict] = []
        self.other: list[str] = []
        self._thread = threading.Thread(target=self._read, args=(process,), daemon=True)
        self._thread.start()

    def _read(self, process) -> None:
        for line in process.stderr:
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                self.other.append(line.rstrip())
                continue
            if "metrics" in record:
                self.metrics.append(record["metrics"])
            elif record.get("level") in ("WARNING", "ERROR", "CRITICAL"):
                self.other.append(record.get("message", line))

    def counters(self) -> tuple[int, int, int]:
        """(processed, dropped, rejected) up to the newest metrics line."""
        if not self.metrics:
            return 0, 0, 0
        last = self.metrics[-1]
        return sum(m["frames"] for m in self.metrics), last["dropped_frames"], last["rejected_total"]


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="baxter_guard_soak."))
    port = free_port()
    os.environ.update(
        {
            "ROS_MASTER_URI": f"http://127.0.0.1:{port}",
            "ROS_IP": "127.0.0.1",
            "ROS_HOSTNAME": "localhost",
            "ROS_HOME": str(work / "ros"),
            "ROS_LOG_DIR": str(work / "ros" / "log"),
        }
    )
    master = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    daemon = None
    try:
        import rosgraph
        import rospy
        from sensor_msgs.msg import Image, JointState, PointCloud2

        from baxter_guard.io.recording import Recording

        deadline = time.monotonic() + 30
        while not rosgraph.is_master_online():
            if time.monotonic() > deadline or master.poll() is not None:
                print("rosmaster did not start", file=sys.stderr)
                return 1
            time.sleep(0.1)
        recording = Recording.open(args.recording or simulate(work))
        meta = recording.meta
        daemon = subprocess.Popen(
            [
                *CLI,
                "run",
                "--source",
                "ros",
                "--depth-topic",
                DEPTH_TOPIC,
                "--json-logs",
                "--metrics-interval",
                "1",
                *daemon_inputs(work, recording, args.rate),
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        log = DaemonLog(daemon)

        rospy.init_node("baxter_guard_soak", disable_signals=True)
        joint_states = rospy.Publisher(JOINT_STATES_TOPIC, JointState, queue_size=10)
        images = rospy.Publisher(DEPTH_TOPIC, Image, queue_size=10)
        latencies_ms: list[tuple[float, float]] = []  # (arrival monotonic, latency ms)
        latency_lock = threading.Lock()

        def on_results(msg) -> None:
            now_wall, now = time.time(), time.monotonic()
            with latency_lock:
                latencies_ms.append((now, 1000.0 * (now_wall - msg.header.stamp.to_sec())))

        rospy.Subscriber(RESULTS_TOPIC, PointCloud2, on_results, queue_size=1000)
        frames = []
        for frame in recording:
            image = Image(
                height=meta.height,
                width=meta.width,
                encoding="16UC1",
                is_bigendian=0,
                step=2 * meta.width,
                data=frame.depth.astype("<u2").tobytes(),
            )
            frames.append((image, JointState(name=list(meta.joint_names), position=frame.joints.tolist())))
        deadline = time.monotonic() + 120
        while joint_states.get_num_connections() == 0 or images.get_num_connections() == 0:
            if daemon.poll() is not None or time.monotonic() > deadline:
                print(f"the daemon did not subscribe (exit {daemon.poll()}): {log.other[-10:]}", file=sys.stderr)
                return 1
            time.sleep(0.1)

        def send(k: int, with_image: bool) -> None:
            image, state = frames[k % len(frames)]
            stamp = rospy.Time.from_sec(time.time())
            state.header.stamp = stamp
            joint_states.publish(state)
            if with_image:
                image.header.stamp = stamp
                images.publish(image)

        period = 1.0 / args.rate
        for k in range(int(0.5 / period)):  # joint states first: no image before its joint state
            send(0, with_image=False)
            time.sleep(period)

        duration = 60.0 * args.minutes
        print(
            f"soak: {recording.directory} ({len(frames)} frames, looped) at {args.rate:g} Hz for {duration:g} s; "
            f"daemon pid {daemon.pid}",
            flush=True,
        )
        start = time.monotonic()
        load_start = os.getloadavg()
        watched = [os.getpid(), daemon.pid, master.pid]
        cpu_start = cpu_seconds(watched)
        daemon_cpu_start = cpu_seconds([daemon.pid])[1]
        published, rss, reports = 0, [], []
        next_report, next_rss = start + args.report_every, start
        warm: dict | None = None
        window_from = start
        while (now := time.monotonic()) - start < duration:
            if daemon.poll() is not None:
                print(f"the daemon exited ({daemon.returncode}): {log.other[-10:]}", file=sys.stderr)
                return 1
            send(published, with_image=True)
            published += 1
            if now >= next_rss:
                rss.append((now - start, rss_mb(daemon.pid)))
                next_rss += 1.0
            if warm is None and now - start >= args.warmup:
                warm = {
                    "rss_mb": rss[-1][1],
                    "published": published,
                    "counters": log.counters(),
                    "metrics_lines": len(log.metrics),
                }
            if now >= next_report:
                with latency_lock:
                    window = [ms for t, ms in latencies_ms if t >= window_from]
                processed, dropped, rejected = log.counters()
                p = percentiles(window)
                line = {
                    "t_s": round(now - start, 1),
                    "rss_mb": round(rss[-1][1], 1),
                    "latency_ms": p,
                    "published": published,
                    "processed": processed,
                    "dropped": dropped,
                    "rejected": rejected,
                    "stale": bool(log.metrics and log.metrics[-1]["stale"]),
                }
                reports.append(line)
                print(
                    f"[{line['t_s']:6.0f} s] RSS {line['rss_mb']:7.1f} MB  latency p50 {p['p50']} ms "
                    f"p99 {p['p99']} ms  frames {processed}/{published}  dropped {dropped}  rejected {rejected}"
                    f"{'  STALE' if line['stale'] else ''}",
                    flush=True,
                )
                window_from, next_report = now, next_report + args.report_every
            time.sleep(max(0.0, start + published * period - time.monotonic()))

        settle = time.monotonic()
        metrics_before = len(log.metrics)
        while len(log.metrics) < metrics_before + 2 and time.monotonic() - settle < 5:  # a line after the last frame
            time.sleep(0.05)
        processed, dropped, rejected = log.counters()
        rss.append((time.monotonic() - start, rss_mb(daemon.pid)))
        busy, own = (end - begin for end, begin in zip(cpu_seconds(watched), cpu_start))
        daemon_cpu = cpu_seconds([daemon.pid])[1] - daemon_cpu_start
        elapsed = time.monotonic() - start
        with latency_lock:
            all_latencies = [ms for _, ms in latencies_ms]
        warm = warm or {"rss_mb": rss[0][1], "published": 0, "counters": (0, 0, 0), "metrics_lines": 0}
        after_warm = [mb for t, mb in rss if t >= args.warmup] or [rss[-1][1]]
        _, w_dropped, w_rejected = warm["counters"]
        lost = published - processed - dropped - rejected
        summary = {
            "machine": {
                **machine(),
                "load_average_start": load_start,
                "load_average_end": os.getloadavg(),
                # cores the daemon, this feed and rosmaster used, and the cores every other process used
                "soak_cpu_cores": round(own / elapsed, 2),
                "other_cpu_cores": round(max(0.0, busy - own) / elapsed, 2),
            },
            "recording": str(recording.directory),
            "rate_hz": args.rate,
            "seconds": round(elapsed, 1),
            "frames": {
                "published": published,
                "processed": processed,
                "dropped": dropped,
                "rejected": rejected,
                "lost_in_transport": lost,
            },
            "drops": dropped + rejected + lost,
            # lost frames cannot be placed in time: all of them count here too
            "drops_after_warmup": (dropped - w_dropped) + (rejected - w_rejected) + lost,
            "latency_ms": percentiles(all_latencies),
            # the daemon's own: frame in hand to results published, per second; the median of its p50s
            "processing_ms_p50": median([m["processing_ms_p50"] for m in log.metrics]),
            "processing_ms_max": max((m["processing_ms_max"] or 0.0 for m in log.metrics), default=None),
            "processing_ms_max_after_warmup": max(
                (m["processing_ms_max"] or 0.0 for m in log.metrics[warm["metrics_lines"] :]), default=None
            ),
            # the daemon's seconds in which frames were dropped, with its slowest frame in each: a drop in a
            # second whose slowest frame took less than a period came from frames arriving together
            "drop_seconds": [
                {"dropped": m["dropped_frames"] - before["dropped_frames"], "processing_ms_max": m["processing_ms_max"]}
                for before, m in zip(log.metrics, log.metrics[1:])
                if m["dropped_frames"] > before["dropped_frames"]
            ],
            # CPU time of the daemon (every thread) per frame processed: above 1000 / rate_hz ms its
            # loop cannot keep the rate on one core
            "daemon_cpu_ms_per_frame": round(1000.0 * daemon_cpu / max(processed, 1), 2),
            "rss_mb": {
                "start": round(rss[0][1], 1),
                "at_warmup": round(warm["rss_mb"], 1),
                "max_after_warmup": round(max(after_warm), 1),
                "end": round(rss[-1][1], 1),
                "growth_after_warmup": round(max(after_warm) - warm["rss_mb"], 2),
            },
            "warmup_s": args.warmup,
            "daemon_warnings": log.other[:20],
            "reports": reports,
        }
        text = json.dumps(summary, indent=2)
        print(text, flush=True)
        if args.json:
            args.json.write_text(text + "\n")
        return 0
    finally:
        if daemon is not None and daemon.poll() is None:
            daemon.send_signal(signal.SIGINT)
            try:
                daemon.wait(20)
            except subprocess.TimeoutExpired:
                daemon.kill()
        master.terminate()
        master.wait(10)
        subprocess.run(["rm", "-rf", str(work)], check=False)


if __name__ == "__main__":
    sys.exit(main())
