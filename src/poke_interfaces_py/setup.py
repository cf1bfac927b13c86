from glob import glob

from setuptools import find_packages, setup

package_name = 'poke_interfaces_py'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # The scenarios, installed so that installed nodes find them by name.
        ('share/' + package_name + '/config', sorted(glob('config/*.yaml'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PokeRRT stack maintainers',
    maintainer_email='pokerrt@example.com',
    description='Contract of the PokeRRT stack: names, QoS, domain types, conversions.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={'console_scripts': []},
)
