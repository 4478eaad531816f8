name: scout
enabled: yes
