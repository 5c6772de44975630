"""The paper layer (sections 2.5 and 3): evaluation, the ``make paper`` job, the tables beyond
the paper, report tables, the paper's own numbers, and figures. The top of the stack.
"""
