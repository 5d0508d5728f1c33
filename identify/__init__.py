"""identify: CSV logs -> per-axis model J q'' + B q' + Fc sign(q') + offset = k u."""
