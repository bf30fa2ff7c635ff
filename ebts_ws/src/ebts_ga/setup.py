"""ament_python build of ebts_ga: the EBTS core, the coordinator and agent nodes and the table tool."""

import sys
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # the kernels import ebts_ga.core, and the build its kernel_build, from these sources
from ebts_ga.kernel_build import BuildKernels, kernel_extension  # noqa: E402
from ebts_ga.script_build import InstallLeanScripts  # noqa: E402

PACKAGE = 'ebts_ga'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/hook', glob('hook/*')),
        ('share/' + PACKAGE + '/config', glob('config/*')),
        ('share/' + PACKAGE + '/fallback/bin', glob('fallback/*')),
    ],
    install_requires=['setuptools'],
    # numba compiles the kernels ahead of time: no process imports numba at run time
    ext_modules=[kernel_extension(HERE / 'kernels' / 'portable_trig.py', 'ebts_ga.core._portable_trig')],
    # console scripts that import their function, without a metadata lookup at every start
    cmdclass={'build_ext': BuildKernels, 'install_scripts': InstallLeanScripts},
    zip_safe=False,
    maintainer='EBTS developers',
    maintainer_email='ebts@example.com',
    description='EBTS core, the GA coordinator and agent nodes, and the table tool.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'agent = ebts_ga.nodes.agent:main',
            'bag = ebts_ga.bag_tools.cli:main',
            'coordinator = ebts_ga.nodes.coordinator:main',
            'experiment = ebts_ga.tools.experiment_cli:main',
            'report = ebts_ga.tools.report_cli:main',
            'keygen = ebts_ga.tools.keygen_cli:main',
            'table = ebts_ga.tools.table_cli:main',
        ],
    },
)
