"""ament_python build of ebts_ga: the EBTS core, the coordinator and agent nodes and the table tool."""

from glob import glob

from setuptools import find_packages, setup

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
    zip_safe=True,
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
