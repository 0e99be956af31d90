"""The methods a learner switches, declared apart from the engine that compiles them: one
package per switchable thing, one file per method, each package's registry in its __init__.
Taichi-free, so that the loader, the command line and `sandbox validate` read them without
starting the engine (engine/ compiles what a scene uses)."""
