"""ament_python build of ebts_sim: PyBullet evaluators, the simulator worker node, evolve and render."""

from pathlib import Path

from setuptools import find_packages, setup

from ebts_ga.kernel_build import BuildKernels, kernel_extension  # from the built ebts_ga (build_depend)
from ebts_ga.script_build import InstallLeanScripts  # from the built ebts_ga (build_depend)

HERE = Path(__file__).resolve().parent

PACKAGE = 'ebts_sim'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    # numba compiles the kernels ahead of time: no process imports numba at run time
    ext_modules=[kernel_extension(HERE / 'kernels' / 'frame_numerics.py', 'ebts_sim.collective.frame_numerics')],
    # console scripts that import their function, without a metadata lookup at every start
    cmdclass={'build_ext': BuildKernels, 'install_scripts': InstallLeanScripts},
    zip_safe=False,
    maintainer='EBTS developers',
    maintainer_email='ebts@example.com',
    description='PyBullet evaluators of the EBTS tasks, the simulator worker node, evolve and render.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'deploy = ebts_sim.executables:deploy',
            'evolve = ebts_sim.executables:evolve',
            'render = ebts_sim.executables:render',
            'replay = ebts_sim.executables:replay',
            'worker = ebts_sim.executables:worker',
            'world = ebts_sim.executables:world',
        ],
    },
)
