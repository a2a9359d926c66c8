"""Package set-up of tde_fuzzy_controller (ament_python): the controller alone."""

from glob import glob

import numpy
from setuptools import Extension, find_packages, setup

# The control step of up to three joints in C (core/_step3.c): its results must equal the
# Python code's to the bit, so no fused multiply-add contraction and no fast-math (the later
# flags override the interpreter's default CFLAGS). It reads numpy arrays: numpy's headers.
STEP3 = Extension('tde_fuzzy_controller.core._step3',
                  sources=['tde_fuzzy_controller/core/_step3.c'],
                  include_dirs=[numpy.get_include()],
                  extra_compile_args=['-O2', '-ffp-contract=off', '-fno-fast-math'],
                  libraries=['m'])

package_name = 'tde_fuzzy_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    ext_modules=[STEP3],
    # The parameter schema is read with importlib.resources, from the source or installed.
    package_data={package_name + '.ros': ['controller_parameters.yaml',
                                          'trajectory_publisher_parameters.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.fis')),
        ('share/' + package_name + '/config/robots', glob('config/robots/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='TDE-Fuzzy developers',
    maintainer_email='dev@tde-fuzzy.example',
    description='Model-free TDE control of robot arms in torque mode: TDC and the TDE-Fuzzy '
                'controller with its comparison laws.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'controller = tde_fuzzy_controller.ros.controller_node:main',
            'trajectory_publisher = tde_fuzzy_controller.ros.trajectory_publisher:main',
        ],
    },
)
