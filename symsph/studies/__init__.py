"""What users run: scenes, the report and the command line (the top layer)."""
