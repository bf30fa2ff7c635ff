"""The ROS-free EBTS core: behavior tables, their files and rules, and the simple GA.

Pure numpy (sympy for rule minimisation); importing it imports neither rclpy
nor pybullet, so it runs anywhere: in a node, a worker, a notebook or a test.

Row-index convention (used everywhere in EBTS): the n sensor bits S1..Sn of an
agent select row ``r = sum(S_i * 2**(n - i))`` -- the bits read as a binary
number with S1, the first sensor bit, most significant. The genome is the rows
concatenated in index order, each row holding its m actuator bits A1..Am in
actuator order: ``genome[r * m + j]`` is actuator bit ``A(j+1)`` of row ``r``.
Multi-bit fields (a 2-bit force grade, a 2-bit wheel speed, a 3-bit direction)
are stored most significant bit first as well.
"""
from .spec import BitField, BitLayout, TableSpec
from .table import BehaviorTable, row_indices
from .table_io import TableFileError, TableRecord, load_table, save_table
from .sga import GAConfig, GenerationRecord, SimpleGA, evolve
from .search_space import SearchSpace
from .rules import readable_rules
from .table import row_usage
from .task_specs import COLLECTIVE, HAND, TASK_DEFAULTS, TASK_SPECS, TaskDefaults, spec_for_task

__all__ = [
    'BitField', 'BitLayout', 'TableSpec', 'BehaviorTable', 'row_indices',
    'TableFileError', 'TableRecord', 'load_table', 'save_table',
    'GAConfig', 'GenerationRecord', 'SimpleGA', 'evolve', 'SearchSpace',
    'readable_rules', 'row_usage', 'COLLECTIVE', 'HAND', 'TASK_DEFAULTS', 'TASK_SPECS', 'TaskDefaults', 'spec_for_task',
]
