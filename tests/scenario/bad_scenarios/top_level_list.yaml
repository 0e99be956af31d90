# Mistake: a list instead of a mapping at the top level.
- name: not_a_mapping
