"""The methods a learner switches, declared apart from the engine that compiles them: one
package per switchable thing, one file per method, each package's registry in its __init__
(drag/). What a scene only names, and no kernel compiles, is one table in one module: the
observers its `metrics:` may ask for (observers.py, their code in sandbox/observe.py) and the
colour modes it may be drawn in (color_modes.py, drawn by render.py). Taichi-free, so that the
loader, the command line and `sandbox validate` read them without starting the engine
(engine/ compiles what a scene uses)."""
