states: {a: {final: true}}
