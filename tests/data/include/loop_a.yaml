include: loop_b.yaml
robot: adeptone
