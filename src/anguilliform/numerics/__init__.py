"""Time integration of the compiled right-hand side (dopri5, rkc, rosw, Jacobians) and the
plain numpy reference right-hand side used to verify it."""
