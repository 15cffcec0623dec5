"""An attitude controller: sampled PID on the Euler angles with notch filters and saturation.

The fifth component. It imports only the shared root modules (``components.ports``,
``components.linear``), never another component package. The law, its ports and where its
torque acts: README.md here and docs/linearization.md.
"""
