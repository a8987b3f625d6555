"""The default report: families, stages, the run engine, summary files, tables, figures."""
