"""Every figure and the animation, drawn from result files."""
