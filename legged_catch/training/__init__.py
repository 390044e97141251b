"""Training workflow pieces shared by the scripts: run folders, checkpoints, runner construction."""
