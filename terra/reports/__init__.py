"""Report content: what a report computes, its wording, page one, figures and tables (design
and validation reports), and ``build``, the ``terra reports`` glue to the generic batch."""
