from setuptools import find_packages, setup

package_name = 'mm_object_fem'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    package_data={package_name: ['py.typed']},
    install_requires=['setuptools', 'meshio', 'mm_dynamics', 'numba', 'numpy', 'scipy'],
    zip_safe=True,
    maintainer='mm team',
    maintainer_email='dev@mm-team.invalid',
    description='Deformable object finite elements (Tanner 2001 sec. 3). No ROS imports.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            
        ],
    },
)
