from brec_inspect.cli.main import run

run()
