"""What is run with the model: the reproduction and its report, calibration, sweeps, the
muscle protocols and the perturbation experiment."""
