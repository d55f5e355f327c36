"""The command line: thin wiring of importers, models, views, reports and labels."""
