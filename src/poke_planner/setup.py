from glob import glob

from setuptools import find_packages, setup

package_name = 'poke_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob('config/*'))),
        ('share/' + package_name + '/launch', sorted(glob('launch/*.launch.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PokeRRT stack maintainers',
    maintainer_email='pokerrt@example.com',
    description='PokeRRT planners, planner_node and executor_node.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={'console_scripts': [
        'planner_node = poke_planner.nodes.planner_node:main',
        'executor_node = poke_planner.nodes.executor_node:main',
        'recorder_node = poke_planner.nodes.recorder_node:main',
        'run_report = poke_planner.recording.run_report:main',
        'demo_runner = poke_planner.tools.demo:main',
    ]},
)
