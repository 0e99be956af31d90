"""The guided lessons, one file each, numbered in teaching order: lessons/NN_name.py.

Run one as `sandbox lesson N` or `python lessons/NN_name.py [--quick] [--no-input]`; what they
share is in sandbox/lesson.py. An installed package carries this folder as
sandbox.lessons_data (pyproject.toml), as it carries scenarios/ as sandbox.scenarios_data.
"""
