"""The paper's claim measured: conditions x seeds on a process pool, its report and its CLI."""
