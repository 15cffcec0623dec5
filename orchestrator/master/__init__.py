"""The co-simulation master, libcosim's roles apart: slaves (an FMU or an in-process
component), the system (slaves and connections), the exchange over connections, the
algorithms (Jacobi, Gauss-Seidel, iterative; the strong scheme in ``strong``), the execution
from a step counter, the monolithic solve as an execution, and read-only observers."""
