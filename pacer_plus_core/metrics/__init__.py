"""Motion and tracking metrics (definitions in ``shared/reference/metrics.md``)."""
