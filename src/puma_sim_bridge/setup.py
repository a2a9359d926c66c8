"""Package set-up of puma_sim_bridge (ament_python)."""

from glob import glob

from setuptools import Extension, find_packages, setup

# The three-joint physics hot path in C (puma_sim_bridge/_fast3.c): its results must equal
# the Python code's to the bit, so no fused multiply-add contraction and no fast-math
# (the later flags override the interpreter's default CFLAGS).
FAST3 = Extension('puma_sim_bridge._fast3', sources=['puma_sim_bridge/_fast3.c'],
                  extra_compile_args=['-O2', '-ffp-contract=off', '-fno-fast-math'],
                  libraries=['m'])

package_name = 'puma_sim_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    ext_modules=[FAST3],
    package_data={package_name: ['urdf/*.urdf', 'robots/*.yaml', 'simulator_parameters.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/urdf', glob(package_name + '/urdf/*.urdf')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='TDE-Fuzzy developers',
    maintainer_email='dev@tde-fuzzy.example',
    description='PyBullet simulator of a 3-DOF PUMA-type arm (stand-in for the Samsung '
                'Faraman AT2) with rotor inertia, friction and encoder quantization.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'sim = puma_sim_bridge.node:main',
        ],
    },
)
