"""Dataset generation: rover plans with the simulated human's labels, the blocks problem
sets and their candidate plans, the model-based labeller."""
