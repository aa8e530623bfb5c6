"""Time integration of the compiled right-hand side: the compiled methods (dopri5, rkc, rosw,
ark4) with their one contract, status and step-size control, the multi-segment drivers, the
Jacobians, and the plain numpy reference right-hand side used to verify them (:mod:`.integrate`
gathers the public names)."""
