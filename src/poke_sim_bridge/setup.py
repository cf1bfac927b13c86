from glob import glob

from setuptools import find_packages, setup

package_name = 'poke_sim_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob('config/*'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PokeRRT stack maintainers',
    maintainer_email='pokerrt@example.com',
    description='PyBullet poke simulation and the sim_bridge_node.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={'console_scripts': [
        'sim_bridge_node = poke_sim_bridge.sim_bridge_node:main',
    ]},
)
