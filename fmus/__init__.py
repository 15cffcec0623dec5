"""FMI 2.0 co-simulation FMUs of the components: thin pythonfmu facades and their build."""
