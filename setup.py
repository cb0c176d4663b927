"""Packaging for sepso_planner (ament_python: colcon, rosdep and pip all read this)."""

import os

from setuptools import find_packages, setup

package_name = 'sepso_planner'

# The one list of executables. `ros2 run sepso_planner <name>` resolves
# <prefix>/lib/sepso_planner/<name> (see setup.cfg); pip puts them in bin/.
# test/test_package_layout.py reads this literal with `ast`, so keep it a
# plain list of 'name = module:function' strings.
CONSOLE_SCRIPTS = [
    'planner = sepso_planner.nodes.planner_node:main',
    'sim = sepso_planner.nodes.sim_node:main',
    'demo = sepso_planner.demo.cli:main',
    'evolve = sepso_planner.evolver.cli:main',
    'prebuild = sepso_planner.nodes.prebuild:main',
]

# Folders installed verbatim under share/<package>/, sub-folders kept.
SHARE_DIRS = ('config', 'launch')

HERE = os.path.dirname(os.path.abspath(__file__))


def share_data_files(*top_dirs):
    """Return data_files entries for every file below ``top_dirs``.

    config/hyperparams/a.yaml goes to share/sepso_planner/config/hyperparams/,
    so new files are picked up without editing this script. Hidden files and
    __pycache__ folders are skipped; missing folders give nothing. Source
    paths are relative to this file's folder, as setuptools expects.
    """
    entries = []
    for top in top_dirs:
        for root, dirs, files in os.walk(os.path.join(HERE, top)):
            dirs[:] = sorted(
                d for d in dirs if not d.startswith('.') and d != '__pycache__')
            rel_root = os.path.relpath(root, HERE)
            sources = sorted(
                os.path.join(rel_root, f).replace(os.sep, '/')
                for f in files if not f.startswith('.'))
            if sources:
                destination = '/'.join(
                    ['share', package_name] + rel_root.split(os.sep))
                entries.append((destination, sources))
    return entries


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=[
        'sepso_planner', 'sepso_planner.*',
        'sepso_sim', 'sepso_sim.*',
        'sepso_msgs_json', 'sepso_msgs_json.*',
    ]),
    # The contact kernel's C source, compiled on the machine that runs it (sepso_planner/engine/native_contact.py).
    package_data={'sepso_planner.engine': ['native/*.c']},
    data_files=[
        ('share/ament_index/resource_index/packages',
            ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ] + share_data_files(*SHARE_DIRS),
    python_requires='>=3.10',
    install_requires=[
        'numpy>=1.24,<3',
        'PyYAML>=6,<7',
        'torch>=2.1,<3',
    ],
    zip_safe=False,  # native_contact.py reads its C source from the package folder
    maintainer='sepso_planner maintainers',
    maintainer_email='maintainers@sepso-planner.invalid',
    description=(
        'Real-time path planner for dynamic 2-D scenes '
        '(SEPSO: self-evolving particle swarm optimisation)'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': CONSOLE_SCRIPTS,
    },
)
