"""The command line ``msvctl`` (:mod:`msvctl.cli.main`) and its output folders
(:mod:`msvctl.cli.output`)."""
