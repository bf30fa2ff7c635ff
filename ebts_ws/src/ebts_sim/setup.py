"""ament_python build of ebts_sim: PyBullet evaluators, the simulator worker node, evolve and render."""

from setuptools import find_packages, setup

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
    zip_safe=True,
    maintainer='EBTS developers',
    maintainer_email='ebts@example.com',
    description='PyBullet evaluators of the EBTS tasks, the simulator worker node, evolve and render.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'deploy = ebts_sim.deploy_cli:main',
            'evolve = ebts_sim.evolve_cli:main',
            'render = ebts_sim.render_cli:main',
            'replay = ebts_sim.replay_cli:main',
            'worker = ebts_sim.nodes.worker:main',
            'world = ebts_sim.nodes.world:main',
        ],
    },
)
