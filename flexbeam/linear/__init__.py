"""Linear models: linearisation about trim, model reduction, FMU linearisation."""
