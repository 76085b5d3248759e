# Phrasings people say to the robot, with the task graph each one must give, or the refusal.
#
# Every entry has `say` (the instruction) and one of:
#   nodes     pick (find approach manipulate), bring (pick + navigate), find, approach (find approach),
#             find_return (find navigate); then `class`, `color`, `rel` (the target's relations: "on table",
#             "in kitchen" (in_room), "near sofa", "near red cup", "on table=meeting_table" with the world's
#             furniture names after "="), `place` (default "blue box" when the object is picked) and `to`
#             (the final location: "user" or a room name; default none);
#   refuse    words the refusal must contain;
#   limitation  a construction the rule-based parser does not understand: it must be refused (never misread),
#             and it counts as not understood in benchmarks/parser_corpus.py.
# `world: lab` or `world: apartment` gives the parser that world's room and furniture names; `open: true` an
# open vocabulary (the robot's OWLv2 / Grounding DINO), else the built-in object classes.

# ----- the paper's template and plain commands
- {say: "Pick up the bottle and place it in the blue box. And bring the bottle to me.", nodes: bring, class: bottle, to: user}
- {say: "pick up the cup", nodes: pick, class: cup}
- {say: "grab the red can", nodes: pick, class: can, color: red}
- {say: "bring me the apple", nodes: bring, class: apple, to: user}
- {say: "find the book", nodes: find, class: book}
- {say: "go to the bottle", nodes: approach, class: bottle}
- {say: "look for the bowl and come back", nodes: find_return, class: bowl, to: user}
- {say: "put the apple in the red bowl", nodes: pick, class: apple, place: red bowl}
- {say: "take the cup to the kitchen", nodes: bring, class: cup, to: kitchen}
- {say: "Fetch the brown box.", nodes: bring, class: box, color: brown, to: user}

# ----- requests, wishes and questions
- {say: "Please pick up the bottle.", nodes: pick, class: bottle}
- {say: "Could you grab the cup, please?", nodes: pick, class: cup}
- {say: "Can you bring me the book?", nodes: bring, class: book, to: user}
- {say: "Would you bring me the apple?", nodes: bring, class: apple, to: user}
- {say: "Will you fetch the can for me?", nodes: bring, class: can, to: user}
- {say: "Would you mind bringing me the bottle?", nodes: bring, class: bottle, to: user}
- {say: "Would you mind picking up the cup from the floor?", nodes: pick, class: cup, rel: [on floor]}
- {say: "Do you mind grabbing the red can?", nodes: pick, class: can, color: red}
- {say: "Would you be so kind as to fetch my book?", nodes: bring, class: book, to: user}
- {say: "Could you please get me a cup of tea?", nodes: bring, class: cup, to: user}
- {say: "Can you please find the apple?", nodes: find, class: apple}
- {say: "I'd like the red mug.", nodes: bring, class: cup, color: red, to: user}
- {say: "I would like a bottle of water, please.", nodes: bring, class: bottle, to: user}
- {say: "I want the book from the desk.", nodes: bring, class: book, rel: [on desk], to: user}
- {say: "I need the bowl from the kitchen counter.", nodes: bring, class: bowl, rel: [on counter, in kitchen], to: user}
- {say: "Can I have an apple?", nodes: bring, class: apple, to: user}
- {say: "Could I get the blue book?", nodes: bring, class: book, color: blue, to: user}
- {say: "May I have the cup on the table?", nodes: bring, class: cup, rel: [on table], to: user}
- {say: "I'd like you to pick up the can.", nodes: pick, class: can}
- {say: "I need you to bring me the brown box.", nodes: bring, class: box, color: brown, to: user}
- {say: "I want you to find my book.", nodes: find, class: book}
- {say: "I was wondering if you could bring me the apple.", nodes: bring, class: apple, to: user}
- {say: "It would be great if you could grab the bottle from the shelf.", nodes: pick, class: bottle, rel: [on shelf]}
- {say: "Is it possible for you to fetch the cup?", nodes: bring, class: cup, to: user}
- {say: "Would you be able to get the book from the bedroom?", nodes: pick, class: book, rel: [in bedroom]}
- {say: "Are you able to find the red apple?", nodes: find, class: apple, color: red}
- {say: "Where is my book?", nodes: find, class: book}
- {say: "Where's the bottle?", nodes: find, class: bottle}
- {say: "Where are my cups?", nodes: find, class: cup}
- {say: "Do you know where my book is?", nodes: find, class: book}
- {say: "Have you seen the red can?", nodes: find, class: can, color: red}
- {say: "Is there an apple in the kitchen?", nodes: find, class: apple, rel: [in kitchen]}
- {say: "Where did I leave my book?", nodes: find, class: book}
- {say: "Any idea where the bowl is?", nodes: find, class: bowl}
- {say: "Where could my book be?", nodes: find, class: book}
- {say: "Where has my cup gone?", nodes: find, class: cup}
- {say: "Could you find where my book is?", nodes: find, class: book}
- {say: "Help me find the cup.", nodes: find, class: cup}
- {say: "Hey, can you go see if there's a cup in the kitchen?", nodes: find, class: cup, rel: [in kitchen]}
- {say: "can u bring me the cup", nodes: bring, class: cup, to: user}
- {say: "I would really like the apple.", nodes: bring, class: apple, to: user}
- {say: "I'm looking for my book.", nodes: find, class: book}
- {say: "When you get a chance, bring me the bottle.", nodes: bring, class: bottle, to: user}
- {say: "If you can, grab the cup from the dining table.", world: apartment, nodes: pick, class: cup, rel: [on table=dining_table]}
- {say: "Bring me the apple, thanks!", nodes: bring, class: apple, to: user}
- {say: "Thank you! Could you find the cup?", nodes: find, class: cup}
- {say: "I'd love it if you could bring me the book.", nodes: bring, class: book, to: user}
- {say: "Can we have the bowl from the kitchen?", nodes: bring, class: bowl, rel: [in kitchen], to: user}

# ----- a verb after "go" or "come"
- {say: "Go find my book.", nodes: find, class: book}
- {say: "Go get the bottle.", nodes: pick, class: bottle}
- {say: "Go and get the cup.", nodes: pick, class: cup}
- {say: "go fetch the apple", nodes: bring, class: apple, to: user}
- {say: "Come get the can.", nodes: pick, class: can}
- {say: "Go grab the red cup from the kitchen table.", nodes: pick, class: cup, color: red, rel: [on table, in kitchen]}
- {say: "go pick up the book and bring it to me", nodes: bring, class: book, to: user}
- {say: "Go look for the bowl in the living room.", nodes: find, class: bowl, rel: [in living_room]}
- {say: "Run and get the bottle.", nodes: pick, class: bottle}
- {say: "go get me the book", nodes: bring, class: book, to: user}
- {say: "Go to the kitchen and get the cup.", nodes: pick, class: cup, rel: [in kitchen]}
- {say: "Go into the bedroom and find the book.", nodes: find, class: book, rel: [in bedroom]}
- {say: "Head to the kitchen, grab a bowl, and come back.", nodes: bring, class: bowl, rel: [in kitchen], to: user}
- {say: "Come and grab the apple from the coffee table.", nodes: pick, class: apple, rel: [on table]}

# ----- possessives and demonstratives
- {say: "Bring me my book.", nodes: bring, class: book, to: user}
- {say: "Put the apple in your box.", nodes: pick, class: apple}
- {say: "Bring me that cup.", nodes: bring, class: cup, to: user}
- {say: "Pick up this bottle.", nodes: pick, class: bottle}
- {say: "Find those apples.", nodes: find, class: apple}
- {say: "Get Anna's mug.", nodes: pick, class: cup}
- {say: "Bring me John's book from the desk.", nodes: bring, class: book, rel: [on desk], to: user}
- {say: "Put my apple in your red bowl.", nodes: pick, class: apple, place: red bowl}
- {say: "Grab their can.", nodes: pick, class: can}
- {say: "Hand me her notebook.", nodes: bring, class: book, to: user}
- {say: "Find his cup in the office.", nodes: find, class: cup, rel: [in office]}
- {say: "Bring me our red bowl.", nodes: bring, class: bowl, color: red, to: user}

# ----- descriptions after a noun
- {say: "Bring me the cup sitting on the table.", nodes: bring, class: cup, rel: [on table], to: user}
- {say: "Pick up the book that is on the desk.", nodes: pick, class: book, rel: [on desk]}
- {say: "Get the bottle lying on the floor.", nodes: pick, class: bottle, rel: [on floor]}
- {say: "Grab the can which is in the kitchen.", nodes: pick, class: can, rel: [in kitchen]}
- {say: "Fetch the apple that's on the coffee table.", nodes: bring, class: apple, rel: [on table], to: user}
- {say: "Find the bowl standing on the counter.", nodes: find, class: bowl, rel: [on counter]}
- {say: "Bring me the book I left on the desk.", nodes: bring, class: book, rel: [on desk], to: user}
- {say: "Get the red cup that I left in the living room.", nodes: pick, class: cup, color: red, rel: [in living_room]}
- {say: "Pick up the bottle resting on the shelf and put it in the blue box.", nodes: pick, class: bottle, rel: [on shelf]}
- {say: "Take the can located in the kitchen to me.", nodes: bring, class: can, rel: [in kitchen], to: user}
- {say: "Bring me the mug that should be on the kitchen counter.", nodes: bring, class: cup, rel: [on counter, in kitchen], to: user}
- {say: "Grab the book which is lying on the bed.", nodes: pick, class: book, rel: [on bed]}
- {say: "Find the apple placed next to the bowl.", nodes: find, class: apple, rel: [near bowl]}
- {say: "Fetch the brown box that is on the shelf.", nodes: bring, class: box, color: brown, rel: [on shelf], to: user}
- {say: "Could you get me the bottle that is sitting on the table in the kitchen?", nodes: bring, class: bottle, rel: [on table, in kitchen], to: user}
- {say: "Pick up the cup that was on the counter.", nodes: pick, class: cup, rel: [on counter]}

# ----- words before a furniture name, matched to the world's furniture
- {say: "Bring me the bowl on the meeting table.", world: lab, nodes: bring, class: bowl, rel: [on table=meeting_table], to: user}
- {say: "Get the can from the assembly table.", world: lab, nodes: pick, class: can, rel: [on table=assembly_table]}
- {say: "Find the book on the printer desk.", world: lab, nodes: find, class: book, rel: [on desk=printer_desk]}
- {say: "Grab the cup from the kitchen counter.", world: lab, nodes: pick, class: cup, rel: [on counter=kitchen_counter, in kitchen]}
- {say: "Pick up the brown box from the storage rack.", world: lab, nodes: pick, class: box, color: brown, rel: ["on shelf=rack_1,rack_2", in storage]}
- {say: "Bring me the bottle on the workbench.", world: lab, nodes: bring, class: bottle, rel: ["on table=workbench_1,workbench_2,workbench_3"], to: user}
- {say: "Fetch the apple from the coffee table.", world: lab, nodes: bring, class: apple, rel: [on table=coffee_table], to: user}
- {say: "Get the cup on the dining table.", world: apartment, nodes: pick, class: cup, rel: [on table=dining_table]}
- {say: "Bring me the bottle from the kitchen table.", world: apartment, nodes: bring, class: bottle, rel: [on table=kitchen_table, in kitchen], to: user}
- {say: "Find the can on the small table.", world: apartment, nodes: find, class: can, rel: [on table]}
- {say: "Grab the cup from the big wooden table.", nodes: pick, class: cup, rel: [on table]}
- {say: "Bring me the bowl from the meeting table.", nodes: bring, class: bowl, rel: [on table], to: user}
- {say: "Pick up the book on the glass coffee table.", nodes: pick, class: book, rel: [on table]}
- {say: "Grab the can from the white desk.", nodes: pick, class: can, rel: [on desk]}
- {say: "Get the brown box from the hall cabinet.", world: apartment, nodes: pick, class: box, color: brown, rel: [on cabinet=hall_cabinet, in hall]}
- {say: "Find the apple on the coffee table in the living room.", world: apartment, nodes: find, class: apple, rel: [on table=coffee_table, in living_room]}
- {say: "Take the book from the desk in office a.", world: lab, nodes: pick, class: book, rel: [on desk, in office_a]}
- {say: "Grab the can next to the TV cabinet.", world: apartment, nodes: pick, class: can, rel: [near cabinet=tv_cabinet]}
- {say: "Bring me the cup from the table near the window.", limitation: "a reference that is neither an object class, furniture nor room (the window)"}

# ----- a second sentence that says where
- {say: "Go find my book. It should be on the desk in office b.", world: lab, nodes: find, class: book, rel: [on desk, in office_b]}
- {say: "Bring me my book. It's on the desk.", nodes: bring, class: book, rel: [on desk], to: user}
- {say: "Get the cup. It is probably in the kitchen.", nodes: pick, class: cup, rel: [in kitchen]}
- {say: "Please fetch the red mug. I think it's on the coffee table.", nodes: bring, class: cup, color: red, rel: [on table], to: user}
- {say: "I left my book in the bedroom. Can you bring it to me?", nodes: bring, class: book, rel: [in bedroom], to: user}
- {say: "The apple is on the counter. Please bring it here.", nodes: bring, class: apple, rel: [on counter], to: user}
- {say: "Find the bottle, it might be on the shelf.", nodes: find, class: bottle, rel: [on shelf]}
- {say: "Grab the can; you'll find it on the kitchen table.", nodes: pick, class: can, rel: [on table, in kitchen]}
- {say: "Bring me the bowl. You can find it in the kitchen.", nodes: bring, class: bowl, rel: [in kitchen], to: user}
- {say: "Could you get my book? I last saw it on the sofa.", nodes: pick, class: book, rel: [on sofa]}
- {say: "Fetch the apple. It should be next to the bowl.", nodes: bring, class: apple, rel: [near bowl], to: user}
- {say: "Go get the cups. They're on the table.", nodes: pick, class: cup, rel: [on table]}
- {say: "My book should be in office a. Go get it and bring it to me.", world: lab, nodes: bring, class: book, rel: [in office_a], to: user}
- {say: "Hey, the bottle on the counter, could you bring it to me?", nodes: bring, class: bottle, rel: [on counter], to: user}
- {say: "Robot, I need the apple from the kitchen, please bring it to me.", nodes: bring, class: apple, rel: [in kitchen], to: user}
- {say: "I can't find my book, can you look for it?", nodes: find, class: book}
- {say: "I lost my book somewhere in the bedroom.", nodes: find, class: book, rel: [in bedroom]}

# ----- address and filler words
- {say: "Hey robot, bring me the apple.", nodes: bring, class: apple, to: user}
- {say: "Robot, pick up the bottle.", nodes: pick, class: bottle}
- {say: "HermesBot, find the book please.", nodes: find, class: book}
- {say: "Hey there, could you grab the red cup?", nodes: pick, class: cup, color: red}
- {say: "Um, can you get the can?", nodes: pick, class: can}
- {say: "Okay robot, go to the kitchen and find the bowl.", nodes: find, class: bowl, rel: [in kitchen]}
- {say: "Hi! Please fetch the bottle from the counter.", nodes: bring, class: bottle, rel: [on counter], to: user}
- {say: "Excuse me, where is the book?", nodes: find, class: book}
- {say: "Alright, grab the apple and put it in the blue box, then come back.", nodes: bring, class: apple, to: user}
- {say: "So, would you mind getting me the cup right now?", nodes: bring, class: cup, to: user}
- {say: "Sorry, could you find my book when you have a moment?", nodes: find, class: book}

# ----- several steps, particles, searching
- {say: "Pick up the cup, put it in the blue box and bring it to me.", nodes: bring, class: cup, to: user}
- {say: "Grab the bottle from the table then come back to me.", nodes: bring, class: bottle, rel: [on table], to: user}
- {say: "Take the can off the shelf and drop it in the red bowl.", nodes: pick, class: can, rel: [on shelf], place: red bowl}
- {say: "Put the cup back in the box.", nodes: pick, class: cup}
- {say: "Bring back the apple.", nodes: bring, class: apple, to: user}
- {say: "Bring me back the book.", nodes: bring, class: book, to: user}
- {say: "Bring the bottle over here.", nodes: bring, class: bottle, to: user}
- {say: "Hand over the cup.", nodes: bring, class: cup, to: user}
- {say: "Carry the book into the bedroom.", nodes: bring, class: book, to: bedroom}
- {say: "Move the apple to the kitchen.", nodes: bring, class: apple, to: kitchen}
- {say: "Collect the can and return.", nodes: bring, class: can, to: user}
- {say: "pick the bottle up and bring it back", nodes: bring, class: bottle, to: user}
- {say: "Get the cup from the kitchen and bring it to the living room.", nodes: bring, class: cup, rel: [in kitchen], to: living_room}
- {say: "Search the kitchen for the bowl.", nodes: find, class: bowl, rel: [in kitchen]}
- {say: "Look in the bedroom for my book.", nodes: find, class: book, rel: [in bedroom]}
- {say: "Check the shelf for the cup.", nodes: find, class: cup, rel: [on shelf]}
- {say: "Look around the living room for the apple.", nodes: find, class: apple, rel: [in living_room]}
- {say: "Find the apple in the kitchen and come back to me.", nodes: find_return, class: apple, rel: [in kitchen], to: user}
- {say: "Pick up the green bottle next to the red cup.", nodes: pick, class: bottle, color: green, rel: [near red cup]}
- {say: "Grab the cup and put it away.", nodes: pick, class: cup}
- {say: "Take the bottle out of the cabinet and bring it to me.", nodes: bring, class: bottle, rel: [on cabinet], to: user}
- {say: "Pick up the bottle from the kitchen counter and bring it to me in the living room.", nodes: bring, class: bottle, rel: [on counter, in kitchen], to: living_room}
- {say: "Fetch the can from on top of the cabinet.", nodes: bring, class: can, rel: [on cabinet], to: user}
- {say: "Please grab a bottle, any bottle.", nodes: pick, class: bottle}
- {say: "Fetch my book, the red one.", nodes: bring, class: book, color: red, to: user}
- {say: "Bring me the cup, the one on the table.", nodes: bring, class: cup, rel: [on table], to: user}
- {say: "Would you get my cup? It's the red one on the table.", nodes: pick, class: cup, color: red, rel: [on table]}
- {say: "The bottle on the table - grab it.", nodes: pick, class: bottle, rel: [on table]}
- {say: "Bring me an apple from the fruit bowl.", nodes: bring, class: apple, rel: [near bowl], to: user}
- {say: "gimme the cup", nodes: bring, class: cup, to: user}
- {say: "I wanna have the apple.", nodes: bring, class: apple, to: user}
- {say: "Could ya fetch the bottle?", nodes: bring, class: bottle, to: user}
- {say: "Please be so kind and bring me the book.", nodes: bring, class: book, to: user}
- {say: "Quick, bring me the can!", nodes: bring, class: can, to: user}
- {say: "It'd be great if you could fetch the bottle.", nodes: bring, class: bottle, to: user}
- {say: "I would appreciate it if you could bring me the apple.", nodes: bring, class: apple, to: user}
- {say: "Bring me one apple.", nodes: bring, class: apple, to: user}

# ----- more everyday requests
- {say: "Hey, would you grab the apple off the counter for me?", nodes: bring, class: apple, rel: [on counter], to: user}
- {say: "Can you bring my cup over from the living room?", nodes: bring, class: cup, rel: [in living_room], to: user}
- {say: "Please go fetch the blue book that's on the shelf in the bedroom.", nodes: bring, class: book, color: blue, rel: [on shelf, in bedroom], to: user}
- {say: "I'd like a can from the kitchen.", nodes: bring, class: can, rel: [in kitchen], to: user}
- {say: "Could I have the bowl that's on the dining table?", nodes: bring, class: bowl, rel: [on table], to: user}
- {say: "Robot, where did you put my book?", nodes: find, class: book}
- {say: "Go look for the green bottle.", nodes: find, class: bottle, color: green}
- {say: "Grab the mug sitting by the sofa and put it in the blue box.", nodes: pick, class: cup, rel: [near sofa]}
- {say: "Would you mind taking the can to the kitchen?", nodes: bring, class: can, to: kitchen}
- {say: "I need my book. I left it on the bed.", nodes: bring, class: book, rel: [on bed], to: user}
- {say: "Find the cup, it should be somewhere in the living room.", nodes: find, class: cup, rel: [in living_room]}
- {say: "Bring the apple from the kitchen table to me, please.", nodes: bring, class: apple, rel: [on table, in kitchen], to: user}
- {say: "Please could you get the red can off the floor?", nodes: pick, class: can, color: red, rel: [on floor]}
- {say: "Go to the hall and look for a box.", nodes: find, class: box, rel: [in hall]}
- {say: "Fetch me a bowl, please, it's in the kitchen.", nodes: bring, class: bowl, rel: [in kitchen], to: user}
- {say: "Could you go and get my water bottle from the bedroom?", nodes: pick, class: bottle, rel: [in bedroom]}
- {say: "Hey robot! Pick up the cup on the coffee table and bring it back here.", nodes: bring, class: cup, rel: [on table], to: user}
- {say: "Would you kindly put the apple in the red bowl?", nodes: pick, class: apple, place: red bowl}
- {say: "Where's my red mug?", nodes: find, class: cup, color: red}
- {say: "I'm looking for the book that was on the desk.", nodes: find, class: book, rel: [on desk]}
- {say: "Could you bring the bottle lying next to the bed to me?", nodes: bring, class: bottle, rel: [near bed], to: user}
- {say: "Take the bowl off the counter and bring it to the living room.", nodes: bring, class: bowl, rel: [on counter], to: living_room}
- {say: "Get me my notebook from the office, please.", nodes: bring, class: book, rel: [in office], to: user}
- {say: "Have you seen the apple? I think it's in the kitchen.", nodes: find, class: apple, rel: [in kitchen]}
- {say: "Can you help me find my cup? It might be on the counter.", nodes: find, class: cup, rel: [on counter]}
- {say: "Go grab me a can.", nodes: bring, class: can, to: user}
- {say: "Bring the red cup that is on the table here.", nodes: bring, class: cup, color: red, rel: [on table], to: user}
- {say: "Please find the book and then come back to me.", nodes: find_return, class: book, to: user}
- {say: "Would you be able to bring me the bowl from the shelf?", nodes: bring, class: bowl, rel: [on shelf], to: user}
- {say: "Collect the bottle from the bedroom and drop it in the blue box.", nodes: pick, class: bottle, rel: [in bedroom]}
- {say: "Grab the book from the table in the living room, thanks.", nodes: pick, class: book, rel: [on table, in living_room]}
- {say: "Is there a bottle on the kitchen counter?", nodes: find, class: bottle, rel: [on counter, in kitchen]}
- {say: "Can you go to the bedroom and bring me the book?", nodes: bring, class: book, rel: [in bedroom], to: user}
- {say: "Okay, so I'd like the apple that's next to the bowl.", nodes: bring, class: apple, rel: [near bowl], to: user}
- {say: "Bring over the green bottle.", nodes: bring, class: bottle, color: green, to: user}
- {say: "Could you put my cup in your box and come back?", nodes: bring, class: cup, to: user}
- {say: "My cup is in the kitchen; could you fetch it for me?", nodes: bring, class: cup, rel: [in kitchen], to: user}
- {say: "Deliver the apple to the bedroom, please.", nodes: bring, class: apple, to: bedroom}
- {say: "Find my book, please. You'll probably find it on the sofa.", nodes: find, class: book, rel: [on sofa]}
- {say: "Pick up the can that's lying on the floor in the hall.", nodes: pick, class: can, rel: [on floor, in hall]}

# ----- open vocabulary (the robot's detector looks for any noun)
- {say: "pick up the stapler", open: true, nodes: pick, class: stapler}
- {say: "bring me the red stapler", open: true, nodes: bring, class: stapler, color: red, to: user}
- {say: "Could you find my keys?", open: true, nodes: find, class: key}
- {say: "Grab the remote control from the sofa.", open: true, nodes: pick, class: remote control, rel: [on sofa]}
- {say: "I'd like my phone from the desk.", open: true, nodes: bring, class: phone, rel: [on desk], to: user}
- {say: "Fetch the tennis ball.", open: true, nodes: bring, class: tennis ball, to: user}
- {say: "Put the banana in the red bowl.", open: true, nodes: pick, class: banana, place: red bowl}
- {say: "Where is my wallet?", open: true, nodes: find, class: wallet}
- {say: "Hey robot, can you bring me the small black notebook?", open: true, nodes: bring, class: book, color: black, to: user}
- {say: "Bring me the pen next to the laptop.", open: true, nodes: bring, class: pen, rel: [near laptop], to: user}
- {say: "Pick up the toy car and put it in the blue box.", open: true, nodes: pick, class: toy car}
- {say: "Find the plant in the living room.", open: true, nodes: find, class: plant, rel: [in living_room]}
- {say: "Take the mug to the kitchen.", open: true, nodes: bring, class: cup, to: kitchen}
- {say: "Go find my charger. It should be on the desk in office b.", open: true, world: lab, nodes: find, class: charger, rel: [on desk, in office_b]}
- {say: "Would you mind getting me the yellow sponge lying on the kitchen counter?", open: true, nodes: bring, class: sponge, color: yellow, rel: [on counter, in kitchen], to: user}
- {say: "Could you bring me my reading glasses from the nightstand?", open: true, nodes: bring, class: reading glass, rel: [on cabinet], to: user}
- {say: "Grab the TV remote off the couch.", open: true, nodes: pick, class: tv remote, rel: [on sofa]}
- {say: "Please find my car keys.", open: true, nodes: find, class: car key}
- {say: "Pick up the teddy bear lying on the floor.", open: true, nodes: pick, class: teddy bear, rel: [on floor]}
- {say: "Go get the blue umbrella by the door.", open: true, nodes: pick, class: umbrella, color: blue, rel: [near door]}
- {say: "pick up the shiny bottle", open: true, nodes: pick, class: shiny bottle}
- {say: "Bring me the stapler on the meeting table.", open: true, world: lab, nodes: bring, class: stapler, rel: [on table=meeting_table], to: user}
- {say: "Bring me the charger that's plugged in next to the bed.", open: true, limitation: "descriptions by an unknown verb (plugged in)"}
- {say: "bring me something", open: true, refuse: "does not name an object"}
- {say: "bring me the table", open: true, refuse: "only a small object"}
- {say: "throw the ball", open: true, refuse: "'throw' is not an action the robot knows"}

# ----- refused: not a task the robot can do, or not one object
- {say: "throw the bottle", refuse: "'throw' is not an action the robot knows (the actions are: pick up"}
- {say: "kick the can", refuse: "'kick' is not an action"}
- {say: "eat the apple", refuse: "'eat' is not an action"}
- {say: "wash the cup", refuse: "'wash' is not an action"}
- {say: "open the cabinet", refuse: "'open' is not an action"}
- {say: "can you dance?", refuse: "'dance' is not an action"}
- {say: "pick up the stapler", refuse: "'stapler'"}
- {say: "don't touch the cup", refuse: "negations"}
- {say: "pick up the cup and the bottle", refuse: "one instruction moves one object"}
- {say: "bring me two apples", refuse: "one instruction moves one object"}
- {say: "put the cup on the table", refuse: "cannot place an object on furniture"}
- {say: "go to the kitchen", refuse: "names no object"}
- {say: "pick it up", refuse: "refers to no object"}
- {say: "hello robot", refuse: "asks for nothing"}
- {say: "The cup is on the table.", refuse: "names 'the cup' but not what to do"}
- {say: "My book is in the bedroom.", refuse: "not what to do"}
- {say: "pick up the shiny bottle", refuse: "'shiny'"}
- {say: "I'd like a giraffe", refuse: "'giraffe'"}
- {say: "bring the cup to the table", refuse: "'to the table'"}
- {say: "put the box in the box", refuse: "could be the blue box itself"}
- {say: "pick up the red blue cup", refuse: "two colours"}
- {say: "take the cup to the kitchen and bring it to me", refuse: "cannot also end at"}
- {say: "put the apple in the red bowl and bring it to me", refuse: "cannot also be brought back"}
- {say: "Go find the cup. It should be.", refuse: "it has no action"}
- {say: "It's on the desk.", refuse: "refers to no object"}

# ----- constructions the rule-based parser does not understand (refused, never misread)
- {say: "Could you bring me something to drink?", limitation: "a need instead of an object (something to drink)"}
- {say: "Bring me the cup on the left.", limitation: "left / right of the speaker or of another object"}
- {say: "Bring me the biggest apple.", limitation: "superlatives and comparisons (biggest, closest)"}
- {say: "Pick up the second bottle from the left.", limitation: "ordinals (the second bottle)"}
- {say: "Bring me a cup if there is one in the kitchen.", limitation: "conditions (if there is one)"}
- {say: "Take the cup to John.", limitation: "people by name as destinations"}
- {say: "Bring me the cup you saw earlier.", limitation: "references to earlier missions (the cup you saw)"}
- {say: "After you find the cup, bring it to me.", limitation: "subordinate clauses (after you find ...)"}
- {say: "Put the cup under the table.", limitation: "prepositions other than on / in / near / from (under, behind)"}
- {say: "Is the cup in the kitchen?", limitation: "yes/no questions about the world"}
- {say: "Bring me whatever is on the table.", limitation: "an object given only by where it is (whatever is on the table)"}
- {say: "Could you tidy up the kitchen?", limitation: "tasks that are not about one object (tidy up)"}
- {say: "Bring me the bottle that is not on the table.", limitation: "negated descriptions"}
- {say: "Get me the cup and then the bowl.", limitation: "more than one object in one instruction"}
- {say: "Could you get me something from the kitchen, the red cup?", limitation: "the object named after a vague word (something ..., the red cup)"}
- {say: "Bring me the blue one.", limitation: "an object named only by 'one', with nothing before it"}
- {say: "Put the apple in the bowl on the table.", limitation: "where the place container is (the bowl on the table)"}
- {say: "Find the book and come back to tell me.", limitation: "reporting back (tell me, show me)"}
- {say: "Grab me a soda can from the fridge.", limitation: "furniture types beyond table, desk, shelf, counter, cabinet, chair, sofa, bed"}
