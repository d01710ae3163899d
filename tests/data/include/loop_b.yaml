include: loop_a.yaml
