"""Synthesis: seamless transitions, choreography from a plan, motion graphs.

The API the commands (and the TUI, from a worker thread) use:

    from mocapterm.synthesis import find_transitions, make_transition
    cands = find_transitions(a, b, n=5, window_s=0.3)       # best first
    motion, report = make_transition(a, b, cands, method="crossfade", window_s="auto")

- ``find_transitions(a, b, n, window_s, a_range=, b_range=, min_play_s=)`` ->
  ``list[Candidate]``: Kovar-Gleicher-Pighin window distance for all frame pairs at once
  (search.py); a Candidate has ``frame_a``, ``frame_b`` (window starts), ``window``
  (frames), ``cost`` (RMS cm of the aligned windows), ``rotation``/``offset`` (B's
  placement in A's frame). Clips on different skeletons raise SynthesisError naming the
  joints that differ.
- ``make_transition(a, b, candidate, method=, window_s=None|seconds|"auto", cleanup=True,
  options=)`` -> ``(Motion, SeamReport)``: A, the transition, then B, with feet pinned
  through the seam; ``report.metrics`` holds the seam jerk ratio, foot skating and pose
  jump (metrics.py). ``candidate`` may be the list find_transitions returned: with an auto
  window the candidate and the window are chosen together (``report.picked`` says which).
  ``compare_methods`` adds the naive cut and linear crossfade.
- ``Plan`` / ``choreograph(plan)`` (choreo.py): a whole piece from a TOML plan.
- ``build_graph`` / ``walk_graph`` (graph.py): motion graphs stored as JSON.

Methods are Synthesizer plugins (base.py): crossfade, linear, inertialize, cut built in.
Everything here is pure computation (no terminal output), so it runs in any thread.

Names are imported on first use, so loading the built-in plugin (every CLI start) stays cheap.
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "Synthesizer": ".base", "get_synthesizer": ".base", "synthesizer_names": ".base",
    "SynthesisError": ".pairing", "Candidate": ".search", "find_transitions": ".search",
    "SeamReport": ".judge", "compare_methods": ".transition", "make_transition": ".transition",
}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
