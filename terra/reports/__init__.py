"""Report content: design computations, report text, the calculation sheet, figures, and
the ``terra reports`` glue between cases and the generic notebook batch."""
