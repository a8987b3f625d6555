"""The command line ``dfcn-response``: parser and handlers, option checks, subcommands."""
