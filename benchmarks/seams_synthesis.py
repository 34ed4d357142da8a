"""Seam quality on the corpus dance clips: the figures of docs/synthesis.md.

    python benchmarks/seams_synthesis.py          # prints Markdown tables

For each ordered pair of clips on one skeleton (the CMU salsa partners 60_01 / 61_01; the
four Bandai Namco clips), the best CANDIDATES transitions (mocapterm.synthesis.find_transitions,
defaults) are offered to the crossfade and the inertialization (window "auto": candidate
and window chosen together, feet pinned), and, on the crossfade's transition and window,
a naive cut and a plain linear crossfade are made (no clean-up). "pick" says which
candidate (1: the cheapest) the method took. Each row gives the seam jerk ratio (<= 1: the seam's roughest frame is no
rougher than the captures' 99th percentile frame), foot skating against the sources' own,
and pose jump against the sources' 99th percentile.
"""

from __future__ import annotations

import itertools

from common import CORPUS, machine, table

import mocapterm
from mocapterm.synthesis import compare_methods, find_transitions

CANDIDATES = 5
GROUPS = {
    "CMU salsa (120 fps, 43 joints)": ["60_01_scaled", "61_01_scaled"],
    "Bandai Namco (30 fps, 22 joints)": ["bandai_kick_normal_001", "bandai_bow_musical_001",
                                         "bandai_walk_happy_001", "bandai_walk-turn-left_masculine_001"],
}


def short(name: str) -> str:
    return name.replace("bandai_", "").replace("_001", "").replace("_scaled", "")


def rows_for(names: list[str]):
    clips = {n: mocapterm.load(CORPUS / "bvh" / f"{n}.bvh") for n in names}
    for x, y in itertools.permutations(names, 2):
        a, b = clips[x], clips[y]
        cands = find_transitions(a, b, n=CANDIDATES)
        reports = {}
        for method in ("crossfade", "inertialize"):
            _, reps = compare_methods(a, b, cands, method, window_s="auto")
            reports[method] = reps[0]
            if method == "crossfade":
                reports.update(cut=reps[1], linear=reps[2])
        for method, r in reports.items():
            m = r.metrics
            yield {"A -> B": f"{short(x)} -> {short(y)}" if method == "crossfade" else "",
                   "cost cm": f"{r.candidate.cost:.1f}" if method in ("crossfade", "inertialize") else "",
                   "pick": str(r.picked + 1) if method in ("crossfade", "inertialize") else "",
                   "method": method + ("" if method in ("cut", "linear") else " + IK feet"),
                   "window": f"{r.candidate.window / a.fps:.1f} s",
                   "jerk ratio": f"**{m['seam_jerk_ratio']:.2f}**" if m["seam_jerk_ratio"] <= 1
                   else f"{m['seam_jerk_ratio']:.2f}",
                   "skating cm/s (source)": f"{m['foot_skating_cm_s']:.1f} ({m['source_foot_skating_cm_s']:.1f})",
                   "pose jump cm (source p99)": f"{m['pose_jump_cm']:.1f} ({m['source_pose_jump_p99_cm']:.1f})"}


def main():
    print(f"Machine: {machine()}\n")
    cols = ["A -> B", "pick", "cost cm", "method", "window", "jerk ratio", "skating cm/s (source)",
            "pose jump cm (source p99)"]
    for title, names in GROUPS.items():
        print(f"### {title}\n")
        print(table(list(rows_for(names)), cols))
        print()


if __name__ == "__main__":
    main()
