"""ament_python build of ebts_sim: PyBullet tasks, simulator worker and live world."""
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
    description='PyBullet tasks and the simulator worker and live world nodes of EBTS.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'evolve = ebts_sim.evolve_cli:main',
            'render = ebts_sim.render_cli:main',
            'worker = ebts_sim.nodes.worker:main',
        ],
    },
)
