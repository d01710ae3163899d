include: [bad_section.yaml]
robot: adeptone
