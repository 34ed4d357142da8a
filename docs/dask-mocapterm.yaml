# Dask settings that suit mocapterm's batches (docs/scale.md, "Settings for mocapterm's
# tasks"). Put this file in /etc/dask/ or ~/.config/dask/ on the scheduler's and the
# workers' machines, or point DASK_CONFIG at it before starting `dask scheduler` and
# `dask worker`.
distributed:
  scheduler:
    # A worker gets a task only when one of its threads is free: a lost worker, or one
    # restarted past a time limit, takes no queued task with it.
    worker-saturation: 1.0
  worker:
    profile:
      # The statistical profiler off: it halves an idle worker's CPU.
      enabled: false
  nanny:
    pre-spawn-environ:
      # glibc gives freed memory back to the system only in pieces over 32 MiB, not over
      # Dask's 64 KiB: a codec frees and allocates tens of MB a file, and giving it back
      # each time costs page faults (system time) on the next file.
      MALLOC_TRIM_THRESHOLD_: 33554432
