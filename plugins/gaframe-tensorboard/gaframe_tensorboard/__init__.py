"""gaframe-tensorboard: a run's scalars and fitness histograms as TensorBoard event files
(``gaframe run --track tensorboard``)."""
