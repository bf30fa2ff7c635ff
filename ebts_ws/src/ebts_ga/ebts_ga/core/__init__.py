"""The ROS-free EBTS core: behavior tables, their files and rules, the simple GA, and the tasks.

Pure numpy (and numba for portable_math); importing it imports neither rclpy nor pybullet, so it runs
anywhere: in a node, a worker, on a robot, in a notebook or a test.

Row-index convention (used everywhere in EBTS): the n sensor bits S1..Sn of an
agent select row ``r = sum(S_i * 2**(n - i))`` -- the bits read as a binary
number with S1, the first sensor bit, most significant. The genome is the rows
concatenated in index order, each row holding its m actuator bits A1..Am in
actuator order: ``genome[r * m + j]`` is actuator bit ``A(j+1)`` of row ``r``.
Multi-bit fields (a 2-bit force grade, a 2-bit wheel speed, a 3-bit direction)
are stored most significant bit first as well.
"""

from .genome import genome_from_string, genome_to_string, validate_genome
from .rules import readable_rules
from .search_space import SearchSpace
from .sga import GAConfig, GenerationRecord, SimpleGA, advance, evolve
from .spec import BitField, BitLayout, TableSpec
from .table import BehaviorTable, row_bits, row_counts, row_indices, row_usage
from .table_io import TableFileError, TableRecord, load_table, save_table
from .tasks import COLLECTIVE, HAND, TASKS, Task, TaskParams, get_task

__all__ = [
    'BitField',
    'BitLayout',
    'TableSpec',
    'BehaviorTable',
    'row_bits',
    'row_counts',
    'row_indices',
    'row_usage',
    'genome_from_string',
    'genome_to_string',
    'validate_genome',
    'TableFileError',
    'TableRecord',
    'load_table',
    'save_table',
    'GAConfig',
    'GenerationRecord',
    'SimpleGA',
    'advance',
    'evolve',
    'SearchSpace',
    'readable_rules',
    'COLLECTIVE',
    'HAND',
    'TASKS',
    'Task',
    'TaskParams',
    'get_task',
]
