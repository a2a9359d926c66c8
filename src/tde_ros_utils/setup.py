"""Package set-up of tde_ros_utils (ament_python): process set-up shared by the nodes."""

from setuptools import find_packages, setup

package_name = 'tde_ros_utils'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='TDE-Fuzzy developers',
    maintainer_email='dev@tde-fuzzy.example',
    description='Executor choice and clean SIGINT/SIGTERM handling shared by the nodes of '
                'the TDE-Fuzzy workspace.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
)
