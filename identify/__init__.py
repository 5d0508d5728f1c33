"""identify: CSV logs -> per-axis model J q'' + B q' + Fc sign(q') + offset = k u.

Modules: ``logs`` (CSV reading, validation, units), ``tsp`` and ``fit`` (signal-compression
path, ZOH-exact fit), ``idim`` (inverse-model least squares for any log), ``estimate``
(method choice, model.json entries), ``model`` (model.json), ``quality`` (fit figures and
checks), ``bode`` (empirical response and Bode plots).
"""
