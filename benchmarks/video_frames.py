"""A strip of frames from an evaluation video, for the docs: what a policy did, at a glance.

    python benchmarks/video_frames.py results/act_execution_horizon/n10/videos/.../eval_episode_3.mp4 \
        --times 3 6 9 12 --out docs/images/act_episode_3.png --label "n_action_steps 10, seed 1003: slipped"

Decodes the video with PyAV (LeRobot's own dependency), takes the frame nearest each time (seconds), and lays
them side by side with their times written under them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def frames_at(video: Path, times_s: list[float]) -> list[tuple[float, np.ndarray]]:
    import av

    wanted = sorted(times_s)
    picked: list[tuple[float, np.ndarray]] = []
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        last = None
        for frame in container.decode(stream):
            t = float(frame.pts * stream.time_base)
            while wanted and t >= wanted[0]:
                picked.append((t, frame.to_ndarray(format="rgb24")))
                wanted.pop(0)
            last = (t, frame)
            if not wanted:
                break
        if wanted and last is not None:  # times past the end: the last frame
            picked += [(last[0], last[1].to_ndarray(format="rgb24")) for _ in wanted]
    return picked


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("video", type=Path)
    parser.add_argument("--times", type=float, nargs="+", required=True, help="seconds into the video")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--label", default="")
    args = parser.parse_args()
    if not args.video.is_file():
        print(f"no video {args.video}", file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames = frames_at(args.video, args.times)
    fig, axes = plt.subplots(1, len(frames), figsize=(3.2 * len(frames), 2.9), dpi=110, squeeze=False)
    for ax, (t, image) in zip(axes[0], frames, strict=True):
        ax.imshow(image)
        ax.set_axis_off()
        ax.set_title(f"{t:.1f} s", fontsize=9)
    if args.label:
        fig.suptitle(args.label, fontsize=10)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out)
    plt.close(fig)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
