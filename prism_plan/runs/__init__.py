"""The run: configuration, the harness and its work units, executors, the results store and run folders."""
