"""Step-response experiments and their metrics (the paper's controller tuning)."""

from rollocli.tune.metrics import StepMetrics, step_metrics

__all__ = ["StepMetrics", "step_metrics"]
